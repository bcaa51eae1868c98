# Thin wrapper: deps -> configure -> build -> verify / test. Every target works from a fresh
# clone on a fresh Debian bookworm machine (deps installs what is missing, as root or via sudo).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build test verify study bench pictures paraview test-sanitize fuzz clean

all: build

deps:
	@.ci/install-deps .ci/debian-packages.txt

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The shipped scenes, then the probes (cases/probes/: scenes a user would write, default keys),
# each set with its own report; both must pass.
verify: build
	$(BUILD)/bin/bbm verify --out $(BUILD)/verify
	$(BUILD)/bin/bbm verify --cases cases/probes --out $(BUILD)/verify/probes

# Accuracy against cost (compare/studies/study.h): the DEM and FEM sweep of a scene family in one
# process, study.json / study.csv / report.md, then the charts (python3-matplotlib, PNG + SVG).
# STUDY names a family or scene of cases/ (or a scene file); STUDY_FLAGS=--quick for a first look.
STUDY ?= fixed_beam
STUDY_FLAGS ?=
study: build
	$(BUILD)/bin/bbm study $(STUDY) --out $(BUILD)/study/$(notdir $(basename $(STUDY))) $(STUDY_FLAGS)
	@/usr/bin/python3 compare/report/study_chart.py $(BUILD)/study/$(notdir $(basename $(STUDY)))/study.json \
	  $(BUILD)/study/$(notdir $(basename $(STUDY))) \
	  || echo "charts: skipped (python3-matplotlib missing? make deps installs it)"

# Pictures of every case in build/verify (compare/report/paraview_case.py), drawn with ParaView's pvbatch
# when ParaView is installed, else with VTK's Python (python3-vtk9), under a headless X server.
# Installs neither ParaView nor anything that conflicts with it (`make paraview` installs it).
RENDER ?= $(shell command -v pvbatch || echo /usr/bin/python3)
pictures: verify
	@.ci/install-deps .ci/debian-packages-pictures.txt
	@status=0; for v in $(BUILD)/verify/*.vtm; do \
	  xvfb-run -a $(RENDER) compare/report/paraview_case.py $$v $${v%.vtm}.png || status=1; done; exit $$status

# Optional: ParaView itself (paraview, python3-paraview; ~500 MB). The suite keeps building and
# testing with it (nothing links VTK; the tests open VTK files with whichever Python has VTK).
paraview:
	@.ci/install-deps .ci/debian-packages-paraview.txt

# libFuzzer on scene loading + validation + --set parsing (clang), seed corpus tests/fuzz/corpus.
FUZZ_SECONDS ?= 60
# Long inputs too (the default stops at 4 096 bytes, below the deep headers that once overflowed
# the parser's stack): up to 128 KiB, above every size limit but the file's own (1 MiB).
FUZZ_MAX_LEN ?= 131072
fuzz: deps
	@.ci/install-deps .ci/debian-packages-fuzz.txt
	CC=clang CXX=clang++ cmake -S . -B $(BUILD)-fuzz -DBBM_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build $(BUILD)-fuzz -j $(JOBS)
	mkdir -p $(BUILD)-fuzz/corpus && cp tests/fuzz/corpus/* $(BUILD)-fuzz/corpus/
	$(BUILD)-fuzz/bin/fuzz_scene -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	  -max_len=$(FUZZ_MAX_LEN) -timeout=20 -rss_limit_mb=4096 $(BUILD)-fuzz/corpus

# The whole suite under ASan + UBSan. Leaks are checked everywhere but in the tests that start
# MPI (test_slow: the FEM under mpirun, the AMG static solve; and the one CLI run of the AMG
# solve in FemStack, which turns the check off for its process): Open MPI
# keeps its components' allocations past MPI_Finalize and unloads their libraries, which
# LeakSanitizer can neither symbolise nor suppress by name. The leak-checked stage runs a failed
# test once more: LeakSanitizer's stop-the-world tracer now and then crashes at exit ("Tracer
# caught signal 11", 1 of 171 tests in one run on the 2-core VM under load, not again in 4
# repeats); a test that fails twice fails, and an ASan or UBSan report fails every time.
test-sanitize: deps
	cmake -S . -B $(BUILD)-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBBM_SANITIZE=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD)-sanitize -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir $(BUILD)-sanitize --output-on-failure -j $(JOBS) -LE slow --repeat until-pass:2
	ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir $(BUILD)-sanitize --output-on-failure -j $(JOBS) -L slow

bench: build
	@for b in $(BUILD)/bin/bench_*; do echo "== $$b"; $$b; done
	OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
	  mpirun --oversubscribe -np 2 $(BUILD)/bin/bbm run cases/fixed_beam.toml --only fem

clean:
	rm -rf $(BUILD)

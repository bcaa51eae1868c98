# Thin wrapper: deps -> configure -> build -> verify / test. Every target works from a fresh
# clone on a fresh Debian bookworm machine (deps installs what is missing, as root or via sudo).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build test verify bench clean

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

verify: build
	$(BUILD)/bin/bbm verify --cases cases --out $(BUILD)/verify

bench: build
	@for b in $(BUILD)/bin/bench_*; do echo "== $$b"; $$b; done

clean:
	rm -rf $(BUILD)

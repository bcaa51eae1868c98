# GoogleTest through ctest. Labels: unit (fast, closed forms and invariants), accuracy (the
# paper's tables and accuracy gates), robust (determinism over every shipped case, killed runs),
# slow (long or MPI runs).
add_library(bbm_test_main STATIC test_main.cc)
target_link_libraries(bbm_test_main PUBLIC GTest::gtest bbm_fem)

include(GoogleTest)

# bbm_add_test(NAME LABEL SOURCES...): one executable, each TEST() a ctest entry with LABEL.
function(bbm_add_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bbm_cli bbm_test_main)
  target_compile_definitions(${name} PRIVATE
    BBM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BBM_CLI="$<TARGET_FILE:bbm>")
  add_dependencies(${name} bbm)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

bbm_add_test(test_unit unit
  test_beam.cc test_packing.cc test_model.cc test_scene.cc test_cli.cc test_explicit.cc
  test_vtk.cc test_fem.cc test_compare.cc test_supports.cc
  test_stress.cc test_verdicts.cc test_study.cc test_homogenise.cc test_policy.cc
  test_spectrum.cc test_fem_stack.cc test_force_bounds.cc test_section_statics.cc
  test_ignored_keys.cc test_messages.cc)
bbm_add_test(test_robust robust test_robust.cc)
# Issue 23: names, bounded parsing, caches that cannot lie, atomic and locked outputs, extremes.
bbm_add_test(test_safety robust test_safety.cc test_safety_cache.cc test_safety_outputs.cc)
target_link_libraries(test_safety PRIVATE ZLIB::ZLIB)
bbm_add_test(test_accuracy accuracy test_tables.cc test_explicit_accuracy.cc test_fem_accuracy.cc
  test_verdicts_cli.cc test_transfer.cc test_failure.cc test_plane_strain.cc test_probes.cc
  test_probes_dem.cc test_omega_min.cc)
# test_static_amg.cc is here, not in unit: the AMG solve's library starts Open MPI, whose
# allocations outlive MPI_Finalize, and the sanitizer stage checks leaks in all but this binary
# (Makefile, test-sanitize). It takes seconds, and make test runs it.
bbm_add_test(test_slow slow test_mpi.cc test_explicit_slow.cc test_failure_slow.cc
  test_static_amg.cc)
bbm_add_test(test_honesty slow test_honesty.cc)

# Benchmarks (Google Benchmark; run with `make bench`, Release build).
add_executable(bench_dem bench_dem.cc bench_growth.cc bench_main.cc)
target_link_libraries(bench_dem PRIVATE bbm_dem benchmark::benchmark)
add_executable(bench_fem bench_fem.cc bench_main.cc)
target_link_libraries(bench_fem PRIVATE bbm_fem benchmark::benchmark)

# The allocator tuning of bbm and the benchmarks (dem/alloc_tuning.h), in a process without MPI.
add_executable(alloc_probe alloc_probe.cc)
target_include_directories(alloc_probe PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME allocator_keeps_large_blocks COMMAND alloc_probe)
set_tests_properties(allocator_keeps_large_blocks PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# The gated cases: `bbm verify` over cases/ (exit code 1 if a gate or a Table 1 tolerance fails).
add_test(NAME verify_gates
  COMMAND bbm verify --quiet --cases ${CMAKE_SOURCE_DIR}/cases --out ${CMAKE_BINARY_DIR}/verify-ctest)
set_tests_properties(verify_gates PROPERTIES LABELS accuracy TIMEOUT 300)
# The probes (cases/probes/: scenes a user would write, default keys): each must exit 0.
add_test(NAME verify_probes
  COMMAND bbm verify --quiet --cases ${CMAKE_SOURCE_DIR}/cases/probes
          --out ${CMAKE_BINARY_DIR}/verify-probes-ctest)
set_tests_properties(verify_probes PROPERTIES LABELS accuracy TIMEOUT 600)

# Every VTK output kind (serial .vtm, .pvd frames, the MPI .vtm) opened with VTK's own readers
# under ParaView's or VTK's Python, whichever is installed (skipped when neither is).
add_test(NAME vtk_open
  COMMAND ${CMAKE_SOURCE_DIR}/tests/run_vtk_python.sh ${CMAKE_SOURCE_DIR}/tests/vtk_open.py
          $<TARGET_FILE:bbm> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/vtk-open)
set_tests_properties(vtk_open PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)

# The README's "Your first scene", exactly as written there.
add_test(NAME first_scene
  COMMAND ${CMAKE_SOURCE_DIR}/tests/first_scene.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${CMAKE_BINARY_DIR}/first-scene)
set_tests_properties(first_scene PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 180)

# The house rules (DEVELOPERS.md, "Where things go"): file and function sizes, include direction.
add_test(NAME house COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/house/check_house.py
         ${CMAKE_SOURCE_DIR})
set_tests_properties(house PROPERTIES LABELS unit TIMEOUT 120)

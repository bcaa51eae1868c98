cmake_minimum_required(VERSION 3.18)
project(dem_bbm_verification VERSION 0.12.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(BBM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BBM_FUZZ "Build only the libFuzzer target of scene parsing (needs clang)" OFF)
if(BBM_FUZZ)
  find_package(tomlplusplus REQUIRED)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_library(bbm_scene cases/scene.cc cases/scene_read.cc cases/scene_validate.cc cases/scene_schema.cc
    cases/scene_limits.cc cases/analytic.cc cases/supports.cc cases/beam_statics.cc
    cases/cut_statics.cc)
  target_include_directories(bbm_scene PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(bbm_scene PRIVATE tomlplusplus::tomlplusplus)
  add_executable(fuzz_scene tests/fuzz/fuzz_scene.cc)
  target_link_libraries(fuzz_scene PRIVATE bbm_scene)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  return()
endif()
if(BBM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Static libraries end up in libbbm_fem.so too.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# A library nothing calls is not loaded (ldd build/bin/bbm lists only what the DEM path uses).
add_link_options(-Wl,--as-needed)

add_compile_options(-Wall -Wextra)

# cases: scene schema, loader, closed forms. The root of the dependency direction.
# cases/files.cc: zlib's CRC-32 and the code version that every cache entry carries.
find_package(ZLIB REQUIRED)
add_library(bbm_scene cases/scene.cc cases/scene_read.cc cases/scene_validate.cc cases/scene_schema.cc
  cases/scene_limits.cc cases/analytic.cc cases/supports.cc cases/beam_statics.cc
  cases/cut_statics.cc cases/files.cc)
target_include_directories(bbm_scene PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bbm_scene PRIVATE tomlplusplus::tomlplusplus ZLIB::ZLIB)
set_source_files_properties(cases/files.cc PROPERTIES
  COMPILE_DEFINITIONS BBM_VERSION="${PROJECT_VERSION}")

# dem: the DEM-BBM solver (Eigen only; its VTK files are written without the VTK library, so
# the suite builds beside any ParaView: README, "ParaView").
add_library(bbm_dem dem/packing.cc dem/model.cc dem/model_solve.cc dem/supports.cc dem/metrics.cc dem/calibrate.cc
  dem/explicit.cc dem/bond_kernel.cc dem/integrate.cc dem/explicit_run.cc
  dem/spectrum.cc dem/omega_min.cc dem/vtk_output.cc dem/vtk_supports.cc dem/windows.cc dem/run.cc
  dem/stress.cc dem/diagnostics.cc dem/spd_factor.cc
  dem/homogenise.cc dem/policy.cc dem/blocks.cc dem/static_amg.cc dem/force_bounds.cc
  dem/section.cc)
# cholmod: the static solve's and the spectrum's supernodal Cholesky (dem/spd_factor.h).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
target_include_directories(bbm_dem SYSTEM PRIVATE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(bbm_dem PUBLIC bbm_scene Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE cholmod ${CMAKE_DL_LIBS})
# libbbm_dem_amg.so: the multigrid preconditioner of dem.static_solver = "amg" (Trilinos ML,
# Epetra, MPI), dlopen()ed by the first such solve (dem/static_amg.h), never linked: a DEM
# command without the option loads none of it.
find_package(MPI REQUIRED COMPONENTS CXX)
find_path(TRILINOS_ML_INCLUDE_DIR ml_MultiLevelPreconditioner.h PATH_SUFFIXES trilinos REQUIRED)
foreach(lib trilinos_ml trilinos_epetra trilinos_epetraext trilinos_teuchosparameterlist trilinos_teuchoscore
    trilinos_teuchoscomm)
  find_library(BBM_LIB_${lib} ${lib} REQUIRED)
  list(APPEND BBM_AMG_LIBS ${BBM_LIB_${lib}})
endforeach()
add_library(bbm_dem_amg SHARED dem/amg_ml.cc)
set_target_properties(bbm_dem_amg PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(bbm_dem_amg PRIVATE ${CMAKE_SOURCE_DIR})
target_include_directories(bbm_dem_amg SYSTEM PRIVATE ${TRILINOS_ML_INCLUDE_DIR})
target_link_libraries(bbm_dem_amg PRIVATE ${BBM_AMG_LIBS} MPI::MPI_CXX)
target_compile_options(bbm_dem_amg PRIVATE -Wno-unused-parameter)
target_compile_definitions(bbm_dem PRIVATE BBM_DEM_AMG_LIBRARY="$<TARGET_FILE:bbm_dem_amg>")
add_dependencies(bbm_dem bbm_dem_amg)

# fem_reference: deal.II plane elasticity. deal.II headers only in fem_reference/*.cc.
# Three pieces, so that a command that needs no FEM loads none of its stack (deal.II, Trilinos,
# PETSc, MPI: ~160 MiB, ~0.25 s of start-up): bbm_fem_field, the deal.II-free questions asked of
# a solved field (linked everywhere); bbm_fem, the solver, a shared library the bbm executable
# dlopen()s on its first FEM solve (fem_reference/stack.h); bbm_fem_stack, that loader.
find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
# bbm_fem_field: deal.II-free (questions of a solved field, verdicts, corners, the level cache,
# and the convergence study, which asks bbm_fem for a solver only when a level is not cached).
add_library(bbm_fem_field STATIC fem_reference/sampler.cc fem_reference/convergence.cc
  fem_reference/corners.cc fem_reference/questions.cc fem_reference/cache.cc
  fem_reference/study.cc)
target_link_libraries(bbm_fem_field PUBLIC bbm_scene Eigen3::Eigen)
add_library(bbm_fem SHARED fem_reference/plane_elasticity.cc
  fem_reference/plane_elasticity_assembly.cc fem_reference/plane_elasticity_solve.cc
  fem_reference/plane_elasticity_output.cc fem_reference/manufactured.cc fem_reference/bearings.cc
  fem_reference/level_solver.cc fem_reference/entry.cc)
set_target_properties(bbm_fem PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(bbm_fem SYSTEM PRIVATE ${DEAL_II_INCLUDE_DIRS})
target_link_libraries(bbm_fem PUBLIC bbm_fem_field PRIVATE ${DEAL_II_LIBRARIES_RELEASE} cholmod
                      OpenMP::OpenMP_CXX)
target_compile_definitions(bbm_fem PRIVATE ${DEAL_II_USER_DEFINITIONS} ${DEAL_II_USER_DEFINITIONS_RELEASE})
target_compile_options(bbm_fem PRIVATE -Wno-unused-local-typedefs)
add_library(bbm_fem_stack STATIC fem_reference/stack.cc)
target_link_libraries(bbm_fem_stack PUBLIC bbm_fem_field PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(bbm_fem_stack PRIVATE BBM_FEM_LIBRARY="$<TARGET_FILE:bbm_fem>")
add_dependencies(bbm_fem_stack bbm_fem)

# compare: the comparison itself, the questions both solvers answer, their pairing, verdicts
# and gates (compare/README.md); it reaches the FEM solver only through bbm_fem_stack.
add_library(bbm_compare compare/compare.cc compare/questions.cc compare/answer_dem.cc
  compare/answer_fem.cc compare/gates.cc compare/requirements.cc compare/bars.cc compare/fields.cc
  compare/extremes.cc compare/resultants.cc compare/fem_warnings.cc compare/vtm.cc
  compare/dem_vtk.cc)
target_link_libraries(bbm_compare PUBLIC bbm_dem bbm_fem_stack nlohmann_json::nlohmann_json)
# compare/report: results.json, CSV, Markdown tables, SVG, output folders (compare/report/README.md).
add_library(bbm_report compare/report/report.cc compare/report/case_json.cc compare/report/tables.cc
  compare/report/paths.cc compare/report/output_folder.cc compare/report/failure_svg.cc)
target_link_libraries(bbm_report PUBLIC bbm_compare)
# compare/studies: the accuracy-against-cost study, the transfer table, the failure studies.
add_library(bbm_studies compare/studies/family.cc compare/studies/study.cc
  compare/studies/study_report.cc compare/studies/transfer.cc compare/studies/failure_stability.cc
  compare/studies/failure_fem.cc compare/studies/failure_study.cc
  compare/studies/failure_resolution.cc compare/studies/failure_corner.cc
  compare/studies/failure_solver.cc)
target_link_libraries(bbm_studies PUBLIC bbm_report)
# compare/cli: the subcommands as library calls (the tests call them too), and main.
add_library(bbm_cli compare/cli/commands.cc compare/cli/shared.cc compare/cli/run.cc
  compare/cli/calibrate.cc compare/cli/transfer.cc compare/cli/verify.cc compare/cli/study.cc
  compare/cli/subcommands.cc)
target_link_libraries(bbm_cli PUBLIC bbm_studies PRIVATE CLI11::CLI11)

add_executable(bbm compare/cli/main.cc)
target_link_libraries(bbm PRIVATE bbm_cli CLI11::CLI11)
target_compile_definitions(bbm PRIVATE BBM_VERSION="${PROJECT_VERSION}")

enable_testing()
add_subdirectory(tests)

add_custom_target(verify
  COMMAND $<TARGET_FILE:bbm> verify
  DEPENDS bbm
  USES_TERMINAL)

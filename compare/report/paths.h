// Where outputs go, and what a folder held before (compare/report/paths.cc).
//
//  bbm run SCENE      -> <build>/run/<case>/   (or --out DIR)
//  bbm verify         -> <build>/verify/        (or --out DIR), scenes from <source>/cases
// <build> is the build folder the executable sits in (<build>/bin/bbm, beside CMakeCache.txt),
// <source> the source folder that CMakeCache.txt names; both found from the executable's own
// location, so the defaults are the same from any working directory. A folder holds one run's
// files: each case object of results.json lists its files (`files`, relative to the folder);
// a run replaces the files the previous run listed there, and nothing else: a user's own files
// are left alone (compare/report/output_folder.h).
#pragma once

#include <string>
#include <vector>

namespace bbm::compare {

// The build folder of the running executable, or "" when it does not sit in one.
std::string build_dir_of_executable();
// The source folder named by that build folder's CMakeCache.txt, or "".
std::string source_dir_of_build(const std::string& build_dir);

// Defaults; throw InputError(option, "", reason) saying what to pass when there is none.
std::string default_run_dir(const std::string& case_name);  // option --out
std::string default_verify_dir();                          // option --out
std::string default_cases_dir();                           // option --cases
// <build>/cache/fem (the FEM level cache, fem.h), or "" (no cache) outside a build folder.
std::string default_fem_cache_dir();
// Where the column policy caches its calibrations: <build>/calibration, "" outside a build.
std::string calibration_cache_dir();

// The files a previous run listed in <dir>/results.json (the run-level files results.json,
// results.csv, report.md, calibration.json and accuracy_vs_cost.png included when present),
// as paths inside `dir`. Empty when there is no readable results.json.
std::vector<std::string> previous_outputs(const std::string& dir);

// `path` relative to `dir` when it lies inside it, else as given.
std::string relative_to(const std::string& path, const std::string& dir);

}  // namespace bbm::compare

// Output helpers: atomic file writes and JSON shapes shared by the commands.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "cases/scene.h"
#include "dem/calibrate.h"
#include "dem/model.h"
#include "dem/run.h"
#include "fem_reference/fem.h"

namespace bbm::compare {

// Write `content` to `path` through a temporary file in the same folder and a rename, so a
// reader never sees a half-written file. Throws InputError naming the path if it cannot.
void write_file_atomic(const std::string& path, const std::string& content);

// Create `dir` (and parents) or throw InputError("--out", dir, reason); also refuses a folder
// that cannot be written to.
void ensure_dir(const std::string& dir);

// Check, before any solve, that `path` can be written as a file by write_file_atomic: not a
// folder, its folder exists and is writable. Throws InputError(option, path, reason).
void ensure_writable_file(const std::string& option, const std::string& path);

// Replace non-finite numbers by null so no NaN or Inf ever reaches a JSON file; callers check
// for them first and fail loudly, this is the last guard.
nlohmann::json finite_or_null(double v);

// The DESIGN.md results.json object of one DEM run.
nlohmann::json dem_result_json(const Scene& s, double lambda, const dem::DemRun& run);

// A Verdict as JSON: status, error_estimate (null unless exact or converged), reason, the
// observed and expected exponents and the location (null when not known).
nlohmann::json verdict_json(const Verdict& v);

// The FEM part of results.json: metrics (value, status, error estimate, reason, kind, order
// and its admissible range, exponents, location; "singular" and "exact" as before), size,
// solver and backward errors, why the study stopped, the corners' Williams exponents, wall
// time and the convergence table per level.
nlohmann::json fem_study_json(const Scene& s, const fem::Study& st);

// The FEM study a scene asks for (standard metrics, stop on scene.fem.converge_on).
fem::Study run_fem_study(const Scene& s, const std::string& vtu_path = "");

// The calibrate command's JSON object.
nlohmann::json calibration_json(const Scene& s, const dem::Calibration& c);

// Table 1 / Table 2 of the paper, ours beside theirs, as Markdown and compact terminal text.
struct CalibrationCheck {
  bool checked = false;  // the scene has a tolerance and Table 1 values
  bool pass = true;
  double worst_rel = 0.0;  // largest |ours - paper| / paper over Table 1 entries
};
CalibrationCheck check_calibration(const Scene& s, const dem::Calibration& c);
std::string calibration_table_md(const Scene& s, const dem::Calibration& c);
std::string calibration_table_text(const Scene& s, const dem::Calibration& c);

}  // namespace bbm::compare

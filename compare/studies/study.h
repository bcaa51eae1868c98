// Accuracy against cost: `bbm study SCENE_OR_FAMILY` sweeps, in one process, the DEM (three
// packings, particle sizes from 3 to 40 rows across the depth, static and, where the scene
// allows it and the cost is bounded, explicit; each lambda the scene names) and the FEM (degree
// 1 to 4, every level to the scene's refinements and budget). Every point records its warm
// in-process wall time (median, min and max of >= 3 repetitions), its peak memory, its size and
// the signed error of every compared metric against one reference: the converged FEM study of
// the scene, asked the same question at the same place (for a DEM point: at that point's
// particles, windows and cuts), with the status and error bar of the FEM's verdict, and the
// closed form where the scene has one.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "cases/verdict.h"

namespace bbm::compare {

struct StudyOptions {
  std::string target;     // a scene file, or a scene name or `family` in cases_dir
  std::string cases_dir;  // empty: the source tree's cases/
  std::string out_dir;    // empty: <build>/study/<target>
  bool quick = false;     // fewer sizes and levels (tests, a first look)
  int repetitions = 3;    // timed repetitions per point (>= 3: median, min, max)
  std::string fem_cache_dir;  // the FEM level cache (fem.h); empty: none
  bool quiet = false;
};

struct Timing {
  double median = NAN, min = NAN, max = NAN;
  int repetitions = 0;
};

// The signed error of one metric of one point against the scene's reference.
struct PointError {
  std::string metric;
  double value = NAN;
  double reference = NAN;        // the converged FEM, asked at the same place
  Verdict reference_verdict;     // its status and absolute error bar
  double signed_rel = NAN;       // value / reference - 1
  double reference_rel = NAN;    // the reference's error bar / |reference| (NaN: none)
  double closed_form = NAN;      // the scene's closed form of this metric, where one exists
  double closed_form_rel = NAN;  // value / closed_form - 1
};

struct StudyPoint {
  std::string method;  // "dem" or "fem"
  // DEM
  std::string packing, solver;
  double spacing = NAN, lambda = NAN;
  int rows = 0;  // height / spacing: the particle size as rows across the depth
  long particles = 0, bonds = 0, steps = 0;
  double spectrum_s = NAN, integration_s = NAN;  // explicit: median parts of the wall time
  // FEM
  int degree = 0, level = -1;
  long dofs = 0;
  bool is_reference = false;  // this FEM point is the reference's finest level
  // Both
  Timing wall;                    // warm, in process
  double peak_rss_mib = NAN;      // VmHWM after a reset at the point's start (see study.cc)
  double model_mib = NAN;         // MemoryModel's estimate (cases/scene.h)
  std::string status = "ok";      // "ok", "skipped" or "failed"
  std::string note;
  std::vector<PointError> errors;
};

struct ScaleFit {  // t ~ c n^exponent, least squares in log-log
  std::string series, size;  // e.g. "dem static square_centered", "particles"
  double exponent = NAN;
  int points = 0;
};

struct Cheapest {  // the cheapest point of a method that reaches a threshold for a metric
  std::string method, metric;
  double threshold = 0;  // relative (0.10, 0.05, 0.02, 0.01)
  int point = -1;        // index into SceneStudy::points, -1: none within the sweep
  std::string why_none;
};

struct SceneStudy {
  Scene scene;
  std::vector<std::string> members;  // the family's scenes this sweep stands for
  std::vector<std::string> metrics;  // the compared metrics
  std::string reference_label;       // e.g. "FEM Q2, 6 levels, 50 050 DOFs"
  std::vector<PointError> reference; // the reference's own values (signed_rel unused)
  std::vector<StudyPoint> points;
  std::vector<ScaleFit> fits;
  std::vector<Cheapest> cheapest;
  int fem_solves = 0;  // level solves the study performed (the rest came from the cache)
};

// Pieces, for the tests and the report (compare/studies/study_report.cc).
std::vector<SceneStudy> run_study(const StudyOptions& o, std::ostream* progress);
// A point reaches x when |signed error| plus the reference's own relative error bar is <= x;
// a reference without a bar (not converged, undetermined, singular) is reached by nothing.
bool reaches(const PointError& e, double x);
// ... and every finer size of the same series (DEM: packing, solver, lambda; FEM: degree)
// in the sweep reaches it too: a sign change that crosses the reference is not convergence.
bool reaches_and_stays(const SceneStudy& st, size_t point, const std::string& metric, double x);
void find_cheapest(SceneStudy& st);
void fit_scaling(SceneStudy& st);
nlohmann::json study_json(const std::vector<SceneStudy>& studies, const StudyOptions& o);
std::string study_csv(const std::vector<SceneStudy>& studies);
std::string study_md(const std::vector<SceneStudy>& studies, const StudyOptions& o);
// The "cheapest model that reaches 10 / 5 / 2 / 1 %" table of one scene (Markdown).
std::string cheapest_md(const SceneStudy& st);
std::string point_label(const StudyPoint& p);

}  // namespace bbm::compare

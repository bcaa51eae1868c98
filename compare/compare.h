// One scene, two solvers, the same questions.
//
// The DEM answers from its particles and bonds; the FEM answers the same question the same way:
//  - a particle stress (eq. (10), an average over the particle) is compared with the FEM stress
//    averaged over that particle's disc (clipped to the body), never with a nodal value;
//  - a displacement at a particle is the FEM displacement at the particle's centre;
//  - a section resultant is the sum of the bond forces crossing a vertical cut in the DEM and the
//    integral of the FEM tractions over the same cut.
// The paired FEM values are computed on every level of the FEM convergence study, so each one
// carries its own error estimate. The FEM's global field extremes are reported too, under
// field_*, with the singular flag they earn at clamped corners.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "cases/verdict.h"
#include "compare/extremes.h"
#include "dem/run.h"
#include "fem_reference/fem.h"

namespace bbm::compare {

struct GateResult {
  Gate gate;
  double value = 0.0;
  bool pass = false;
  bool skipped = false;  // the metric was flagged singular or is missing
  // Skipped because the value it bounds is not certified, or its error bar straddles a bound:
  // the gate cannot be judged, and the run fails (exit 1).
  bool unjudged = false;
  std::string note;
};

struct CaseComparison {
  Scene scene;
  bool ran_dem = true;                         // false for --only fem (model built, not solved)
  double lambda = 0.0;
  dem::DemRun dem;
  std::map<std::string, double> dem_metrics;  // the DEM's answers, by metric name
  bool has_fem = false;
  fem::Study fem;                              // FEM answers (paired and field_*) with errors
  std::map<std::string, double> analytic;
  std::vector<std::string> asked;              // scene_metrics(scene)
  std::map<std::string, double> ratios;        // DEM / FEM of the asked metrics
  std::map<std::string, double> comparison;    // field_l2_rel, field_max_rel, particles_compared
  // Verdicts (cases/verdict.h) of every DEM answer, every FEM answer and every ratio, by name;
  // comparison_verdicts for the field errors.
  std::map<std::string, Verdict> dem_verdicts, fem_verdicts, ratio_verdicts, comparison_verdicts;
  // The stress extremes of both methods with their places, each method at the other's place:
  // on the coarse-grained consistent stress (windows), and eq. (10) against disc averages.
  std::vector<PairedExtreme> extremes, extremes_eq10;
  // fem.degree = "auto": which degree the FEM used and why (empty otherwise).
  std::string fem_degree_choice;
  std::vector<std::string> warnings;           // where the DEM is out of its depth
  std::vector<GateResult> gates;
  std::vector<std::string> files;              // VTK files written
  double wall_s = 0.0;
  bool gates_pass() const;
};

struct CompareOptions {
  std::string out_dir;  // VTK output (dem_*.vtp, fem_*.vtu, <case>.vtm); empty: none
  dem::DemRunOptions dem;
  bool run_fem = true;
  bool run_dem = true;                   // false: build the packing only (--only fem)
  const fem::Study* fem_study = nullptr;  // reuse this FEM study (a lambda series)
  // The FEM level cache's folder (fem.h, LevelCache; default_fem_cache_dir()); empty: none.
  // Not used under MPI (each rank holds a piece of the mesh).
  std::string fem_cache_dir;
};

// Every paired metric name (the Table 3 quantities first).
const std::vector<std::string>& paired_metric_names();
// The metrics a scene compares: compare.metrics, or by kind: a column asks for displacements
// and sigma_yy; beams and other scenes the Table 3 quantities, the midspan fibres, the tip or
// midspan deflection and the section resultants. Throws InputError for an unknown name.
std::vector<std::string> scene_metrics(const Scene& s);

// The FEM's answers to the compared questions (and the global field_* ones) on one level,
// asked at the particles and cuts of the DEM packing `p`: what compare_case hands the study.
fem::MetricFn fem_questions(const Scene& s, const dem::Model& m);  // m must outlive it

CaseComparison compare_case(const Scene& s, double lambda, const CompareOptions& o);

}  // namespace bbm::compare

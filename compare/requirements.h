// What a run must certify, and what it reports without failing on (issue 25; DESIGN.md,
// "Verdicts"). Exit 1 answers the user's question: a gate fails or cannot be judged, or a
// quantity the scene requires is not certified (exact or converged). Required are the compared
// displacements and section resultants, the metrics of compare.require, and the FEM side of
// every gate. A stress extreme or window the study cannot bound (a clamped corner's, a bearing
// plate's end) is reported with its reason and, for an extreme, its place, and never fails.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/compare.h"

namespace bbm::compare {

// The metrics of `asked` (scene_metrics) whose FEM value the scene requires certified, and
// the FEM side of its gates (`ratio`, `fem_analytic_ratio`). The study refines for these past
// fem.refinements' default depth (cases/scene.h, FemSettings::refinements).
std::set<std::string> required_metrics(const Scene& s, const std::vector<std::string>& asked);

struct Uncertified {
  std::string metric;
  Verdict verdict;         // the FEM's: neither exact, converged nor singular
  bool required = false;   // then the run exits 1
  bool at_corner = false;  // a stress extreme whose window holds a singular corner or plate end
  std::string why;         // why it is (required) or is not (otherwise) a failure
};

// Every compared FEM value (one with a DEM/FEM ratio; with --only fem, one the study waited
// for) that is neither exact, converged nor singular, classified.
std::vector<Uncertified> uncertified(const CaseComparison& c);

// The lines that make a run exit 1: "case: metric: FEM value <status> (required): reason" for
// each required value not certified, "case: gate metric (on) cannot be judged: note" for each
// gate that cannot be judged. Failed gates are the caller's (they print the bounds).
std::vector<std::string> required_failures(const CaseComparison& c);

// results.json's "uncertified" list and report.md's paragraph on them.
nlohmann::json uncertified_json(const CaseComparison& c);
std::string uncertified_md(const CaseComparison& c);

}  // namespace bbm::compare

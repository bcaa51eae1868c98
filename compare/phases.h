// The phases of compare_case (compare/compare.h), step-8 style: where the questions are asked,
// the DEM's answers, the FEM's answers, the pairing, the verdicts and the gates. Each phase
// takes and returns a named struct; compare_case (compare/compare.cc) is the list of them.
// Internal to compare/: the files of this folder include it, nothing else does.
//
//   places      (questions.cc)   the particles and cuts both solvers are asked at
//   answer_dem  (answer_dem.cc)  the DEM's values, their error bars and verdicts
//   closed_forms(answer_dem.cc)  the scene's closed forms at the cuts actually used
//   answer_fem  (answer_fem.cc)  the FEM study (cached, solved, or a lambda series' reuse)
//   pair, judge (compare.cc), judge_gate (gates.cc)
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "compare/bars.h"
#include "compare/compare.h"
#include "compare/fields.h"
#include "compare/resultants.h"

namespace bbm::compare {

// "_mm", "_mpa", "_kn", "_knm": the unit suffix of a metric name.
std::string unit_of(const std::string& k);

// The places the questions are asked, fixed by the DEM packing so both solvers answer at the
// same particles and cuts.
struct Probes {
  int mid = 0, mid_bottom = 0, mid_top = 0, tip = 0;
  std::vector<int> top;
  double cut_quarter = 0, cut_mid = 0, cut_end = 0, yc = 0;
};
Probes probes(const Scene& s, const dem::Particles& p);
// The DEM is asked at the FEM's cuts (dem/section.h), the moment about the FEM's point.
std::vector<ResultantQuestion> resultant_questions(const Probes& pr);
std::map<std::string, int> fibre_particles(const Probes& pr);
// The fibre bands at the same particles (compare/fields.h, fibre_band).
std::map<std::string, int> fibre_band_particles(const Probes& pr);

// Where both solvers are asked: the probes, the fibre particles and the windows of the packing.
struct Places {
  Probes probes;
  std::map<std::string, int> fibres;
  // False when the DEM has no answers (--only fem, or a run that became unstable: its state is
  // not finite); the windows are still built, for the FEM's questions.
  bool dem_answered = false;
  WindowedDem windows;
};
Places places(const Scene& s, const dem::DemRun& run, bool ran_dem);

// One FEM level's answers to the compared questions, asked at the places of the model `m`.
fem::LevelAnswers ask_fem(const Scene& s, const dem::Model& m, const Places& at,
                          const fem::Sampler& smp, FemFields& fields);

// The DEM's answers: its values by metric name, the error bars an energy-norm bound gives
// (iterative static solves, converged explicit runs) and each value's verdict.
struct DemAnswers {
  std::map<std::string, double> metrics;
  std::optional<DemBars> bars;
  std::map<std::string, Verdict> verdicts;
};
// The DEM run (or, for --only fem, the model only: the particles still say where the questions
// are asked).
dem::DemRun run_dem_side(const Scene& s, double lambda, const CompareOptions& o);
DemAnswers answer_dem(const Scene& s, const dem::DemRun& run, const Places& at);
// analytic_metrics(s), with the resultants at the cuts actually used.
std::map<std::string, double> closed_forms(const Scene& s, const Probes& pr);

// The FEM's answers: the study of every level, the last level's fields (for the field errors
// and the paired extremes), and what the study said on the way.
struct FemAnswers {
  fem::Study study;
  FemFields fields;
  int chosen_degree = 0;              // fem.degree = "auto": the degree chosen; 0 otherwise
  std::string degree_choice;          // ... and why; empty otherwise
  std::vector<std::string> warnings;  // the studies' own, in order
};
FemAnswers answer_fem(const Scene& s, const CompareOptions& o, const dem::Model& m,
                      const Places& at, const std::vector<std::string>& asked);

// One gate of the scene applied to the judged values of `c` (compare/gates.cc).
GateResult judge_gate(const Scene& s, const Gate& g, const CaseComparison& c,
                      const CompareOptions& o);

}  // namespace bbm::compare

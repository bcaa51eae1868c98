// Estimate honesty (label slow, issues 10 and 25): over every shipped case, every probe
// (cases/probes/), the two locking variants of the fixed beam and its adaptive run, every
// compared FEM value that carries an estimate (converged or exact, and the bound of a
// not_converged one) must lie within it of the truth. The truth is exact statics where the
// scene is statically determinate (the cantilever's V and M at a cut: P and P (L - x)) or
// symmetric (the fixed beam's V at a cut: q (L/2 - x)), and otherwise the same question asked
// of a Q4 solve one uniform level finer than the study's finest (level 6 for the adaptive run,
// whose cells at the corners are finer than that), or at the finest level itself where one
// finer would pass kMaxReferenceDofs (the plane-strain probes, whose study went to level 6);
// the reference's own change from the level below is printed beside it. The table is printed
// (it goes into the issue note), with the worst ratio of error to bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "cases/analytic.h"
#include "compare/compare.h"
#include "fem_reference/fem.h"

using namespace bbm;

namespace {

struct Case {
  std::string label;
  Scene scene;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  const std::string fb = BBM_SOURCE_DIR "/cases/fixed_beam.toml";
  // The fixed beam's variants first, beside it: they share its reference solve (cache below).
  out.push_back({"fixed_beam", load_scene(fb)});
  // The locking variants at the study they are about, capped at level 5 (without the cap the
  // study would go on for their deflections to level 8, whose Q4 reference is 12 M DOFs).
  out.push_back({"fixed_beam Q1 (shear locking)",
                 load_scene(fb, {parse_override("fem.degree=1"),
                                 parse_override("fem.refinements=5")})});
  out.push_back({"fixed_beam adaptive", load_scene(fb, {parse_override("fem.adaptive=true")})});
  out.push_back({"fixed_beam Q1 plane strain nu 0.499 (volumetric locking)",
                 load_scene(fb, {parse_override("fem.degree=1"), parse_override("fem.refinements=5"),
                                 parse_override("fem.plane=\"strain\""),
                                 parse_override("material.poisson=0.499")})});
  for (const char* n : {"axial_mesh1", "axial_mesh2", "axial_mesh3", "cantilever",
                        "fixed_beam_s050", "fixed_beam_s025", "simply_supported",
                        "three_point_bending", "probes/propped_cantilever",
                        "probes/deep_cantilever", "probes/fixed_beam_plane_strain_nu030",
                        "probes/fixed_beam_plane_strain_nu045", "probes/steel_beam_mm",
                        "probes/beam_on_bearings_point_load"})
    out.push_back({n, load_scene(std::string(BBM_SOURCE_DIR "/cases/") + n + ".toml")});
  return out;
}

// The Q4 reference answers of a scene at a uniform level (and the level below), cached by
// what the FEM solve depends on.
struct Reference {
  std::unique_ptr<fem::LevelSolution> fine, coarse;
};
std::map<std::string, Reference>& cache() {
  static std::map<std::string, Reference> c;
  return c;
}

// A Q4 level above this is not solved (1.4 M DOFs is about 5.5 GiB with CHOLMOD): the
// reference is then the finest level's own Q4 solve.
constexpr double kMaxReferenceDofs = 1.4e6;

const Reference& reference(const Scene& s, int level) {
  // What the FEM solve depends on: the scene file (bearings, patches) and the overrides.
  std::ostringstream key;
  key << s.file << " " << s.geometry.width << "x" << s.geometry.height << " E"
      << s.material.young << " nu" << s.material.poisson
      << (s.fem.plane_strain ? " strain" : " stress") << " L" << level << " sup";
  for (Edge e : kAllEdges) key << static_cast<int>(s.support(e));
  for (Edge e : kAllEdges) key << " " << s.load(e).line_load.x << "," << s.load(e).line_load.y;
  // One reference held at a time: the solves are large (the probes' take 5 GiB).
  if (!cache().count(key.str())) cache().clear();
  Reference& r = cache()[key.str()];
  if (!r.fine) {
    fem::SolveOptions o;
    o.degree = 4;
    o.plane_strain = s.fem.plane_strain;
    r.fine = std::make_unique<fem::LevelSolution>(fem::solve_level(s, level, o));
    r.coarse = std::make_unique<fem::LevelSolution>(fem::solve_level(s, level - 1, o));
  }
  return r;
}

// Values the statics of the scene fixes exactly (compare.cc computes c.analytic at the cuts).
bool exact_statics(const compare::CaseComparison& c, const std::string& k, double& truth) {
  const auto a = c.analytic.find(k);
  if (a == c.analytic.end()) return false;
  const bool determinate = c.scene.analytic == AnalyticKind::cantilever_end_load &&
                           (k == "v_quarter_kn" || k == "m_mid_knm" || k == "m_end_knm");
  const bool symmetric = c.scene.analytic == AnalyticKind::fixed_beam_uniform && k == "v_quarter_kn";
  if (!determinate && !symmetric) return false;
  truth = a->second;
  return true;
}

}  // namespace

TEST(Honesty, EveryEstimateBoundsTheTrueError) {
  std::printf("\n| case | metric | FEM verdict | FEM value | estimate (bound) | truth | how | "
              "\\|error\\| | estimate >= error |\n|---|---|---|---|---|---|---|---|---|\n");
  int rows = 0, undetermined = 0;
  double worst = 0;  // the largest error / bound of the rows
  std::string without;
  for (const Case& cs : cases()) {
    const Scene& s = cs.scene;
    compare::CompareOptions o;
    const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), o);
    int finest = 0;
    for (const auto& l : c.fem.levels) finest = std::max(finest, l.level);
    int ref_level = s.fem.adaptive ? 6 : finest + 1;
    if (FemSettings::dofs_at(s.geometry, 4, ref_level) > kMaxReferenceDofs) ref_level = finest;
    if (FemSettings::dofs_at(s.geometry, 4, ref_level) > kMaxReferenceDofs) {
      ADD_FAILURE() << cs.label << ": no Q4 reference at level " << ref_level << " within "
                    << kMaxReferenceDofs << " DOFs: nothing to test its estimates against";
      continue;
    }
    const fem::MetricFn ask = compare::fem_questions(s, c.dem.model);
    const Reference* ref = nullptr;
    std::map<std::string, double> fine, coarse;
    for (const std::string& k : c.asked) {
      const auto it = c.fem.metrics.find(k);
      if (it == c.fem.metrics.end() || !c.ratios.count(k)) continue;
      const fem::ConvergedMetric& m = it->second;
      double truth = NAN;
      std::string how;
      if (exact_statics(c, k, truth)) {
        how = "exact statics";
      } else {
        if (!ref) {
          ref = &reference(s, ref_level);
          fine = ask(ref->fine->sampler).values;
          coarse = ask(ref->coarse->sampler).values;
        }
        truth = fine.at(k);
        std::ostringstream h;
        h.precision(2);
        h << "Q4 level " << ref_level << " (its own change " << std::abs(fine.at(k) - coarse.at(k))
          << ")";
        how = h.str();
      }
      const double err = std::abs(m.value - truth), est = m.bound;
      // Not converged values with a bound above the tolerance are checked too: the bound is
      // still a claim. Values without one are listed after the table, with their true error.
      if (!std::isfinite(est)) {
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %s | %s | %.7g | %.7g | %.2g |\n",
                      cs.label.c_str(), k.c_str(), status_name(m.verdict.status), m.value, truth,
                      err / std::abs(truth));
        without += line;
        ++undetermined;
        continue;
      }
      if (m.verdict.gateable()) {
        EXPECT_EQ(est, m.verdict.error_estimate);
      }
      std::printf("| %s | %s | %s | %.7g | %.2g | %.7g | %s | %.2g | %s |\n", cs.label.c_str(),
                  k.c_str(), status_name(m.verdict.status), m.value, est, truth, how.c_str(), err,
                  est >= err ? "yes" : "**NO**");
      EXPECT_GE(est, err) << cs.label << " " << k << ": " << m.verdict.reason;
      if (est > 0) worst = std::max(worst, err / est);
      ++rows;
    }
  }
  std::printf("\nworst |error| / bound over the rows: %.3g\n", worst);
  std::printf("\n%d rows with an estimate or bound; %d compared values without one "
              "(undetermined: no +- to test):\n\n| case | metric | FEM verdict | FEM value | "
              "truth | relative error |\n|---|---|---|---|---|---|\n%s",
              rows, undetermined, without.c_str());
  EXPECT_GT(rows, 40);
}

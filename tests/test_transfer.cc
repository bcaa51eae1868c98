// The held-back scene family (issue 15): scenes the calibration policies were not chosen on,
// defined here and nowhere else, solved under the section policy against the converged FEM of
// the same body, the FEM asked at the DEM's particles (compare_case).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "compare/compare.h"
#include "compare/studies/transfer.h"
#include "dem/homogenise.h"
#include "dem/policy.h"

using namespace bbm;

namespace {

// A short cantilever L/h = 3 under a uniform top load, and a clamped-clamped beam L/h = 4.
std::string held_back(int which, const char* packing, double spacing) {
  std::ostringstream s;
  s.precision(17);
  const bool cant = which == 0;
  s << "name = \"" << (cant ? "short_cantilever" : "clamped_beam_4") << "\"\n"
    << "[geometry]\nwidth = " << (cant ? 1.5 : 4.0) << "\nheight = " << (cant ? 0.5 : 1.0)
    << "\nthickness = 1.0\n"
    << "[material]\nyoung = 30e9\npoisson = 0.25\n"
    << "[supports]\nleft = \"fixed\"\n" << (cant ? "" : "right = \"fixed\"\n")
    << "[loads.top]\nline_load = [0.0, -1e6]\n"
    << "[dem]\npacking = \"" << packing << "\"\nspacing = " << spacing
    << "\ncalibration = \"section\"\n"
    << "[fem]\ndegree = 4\n"
    << "[compare]\nmetrics = [\"uy_tip_mm\", \"uy_mid_mm\", \"sx_mid_top_band_mpa\", "
       "\"sx_mid_bottom_band_mpa\"]\n";
  return s.str();
}

}  // namespace

// The goal of issue 15 for the chosen policy: DEM/FEM of the deflection within 2 % at 10 rows
// or more across the depth, on every packing. The deflection is the midspan particle's nearest
// the centre (the cantilever: the free end's, at mid-depth): compare_case's uy_mid_mm and
// uy_tip_mm, the FEM at the same points. The 2 % is the target, not a fitted band; the
// FEM's own error (Richardson, below 1e-4) is inside it, and is asserted to be known: the
// reference is Q4, which converges on these clamped bodies (the clamped corners are singular:
// Q2 stopped at a bound of 2.5e-4 on the clamped beam's deflection, "not converged", and its
// window stresses did not settle; comparing with such a reference would judge the DEM against
// an unknown).
//
// The midspan fibre bands (compare/fields.h, fibre_band: the edge row's tiles and the next
// row's, 1.5 pitches deep, where the section policy's row weights add to the body's) are held
// to the goal's 5 % on the square_centered and hexagonal packings. The square packing is not
// held to it on the loaded (top) fibre: its lattice is a cubic continuum with nu = 0 (E_x and G
// matched, E at 45 degrees and nu not: dem/README.md), and the stress near the loaded edge of a
// short clamped body is two-dimensional; it reads 0.94-0.95 there (README, "Calibration that
// transfers"), which the test prints. Against the FEM given the lattice's own cubic stiffness
// (material.stiffness) it reads 0.996 / 1.000 at 10 / 20 rows (dem/README.md, "What the square
// packings cannot do").
//
// The hexagonal packing used to be held to a weaker bound here, (1 - n_c r / L)^4 x 0.98: its
// odd rows' end discs, a radius inside the wall, were held there, so half the rows were clamped
// at x = r (its clamped beams 2-10 % stiff at 10 rows). That expectation described the defect,
// not the goal; the policies other than paper now anchor those discs to the wall (dem/README.md,
// "The clamp at the wall"), and the goal is asserted for every packing.
TEST(TransferHeldBack, SectionPolicyOnScenesNotTunedOn) {
  for (int which : {0, 1})
    for (const char* pk : {"square", "square_centered", "hexagonal"})
      for (int rows : {10, 20}) {
        const double H = which == 0 ? 0.5 : 1.0;
        const double spacing = H / rows;
        Scene s = parse_scene(held_back(which, pk, spacing), "held_back.toml");
        dem::resolve_calibration(s, "");
        compare::CompareOptions co;
        const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), co);
        const std::string m = which == 0 ? "uy_tip_mm" : "uy_mid_mm";
        ASSERT_TRUE(c.ratios.count(m));
        const double ratio = c.ratios.at(m);
        std::printf("  %s %s %d rows: %s DEM/FEM %.4f (%s)\n", s.name.c_str(), pk, rows, m.c_str(),
                    ratio, status_name(c.ratio_verdicts.at(m).status));
        for (const char* f : {"sx_mid_top_band_mpa", "sx_mid_bottom_band_mpa"})
          if (c.ratios.count(f))
            std::printf("    %s DEM/FEM %.4f (%s, +- %.1e)\n", f, c.ratios.at(f),
                        status_name(c.ratio_verdicts.at(f).status),
                        c.ratio_verdicts.at(f).error_estimate);
        SCOPED_TRACE(s.name + " " + pk + " " + std::to_string(rows));
        EXPECT_NEAR(ratio, 1.0, 0.02);
        EXPECT_TRUE(c.ratio_verdicts.at(m).gateable()) << c.ratio_verdicts.at(m).reason;
        for (const char* f : {"sx_mid_top_band_mpa", "sx_mid_bottom_band_mpa"}) {
          ASSERT_TRUE(c.ratios.count(f)) << f;
          EXPECT_TRUE(c.ratio_verdicts.at(f).gateable()) << f << ": " << c.ratio_verdicts.at(f).reason;
          if (std::string(pk) != "square" || std::string(f) == "sx_mid_bottom_band_mpa")
            EXPECT_NEAR(c.ratios.at(f), 1.0, 0.05) << f;
        }
      }
}

// The transfer summary's judgements, on rows set by hand (no solve): "within" and "monotone"
// read each ratio's error bar and status. A step between sizes has a direction only when it
// exceeds the two bars together; a ratio without a gateable verdict makes "within" undetermined.
namespace {
compare::TransferRow row(int rows, double ratio, double bar, bool converged = true) {
  compare::TransferRow r;
  r.scene = "beam";
  r.metric = "uy_mid_mm";
  r.packing = Packing::hexagonal;
  r.policy = CalibrationPolicy::section;
  r.rows = rows;
  r.ratio = ratio;
  r.verdict = converged ? Verdict::converged_within(bar)
                        : Verdict::with_reason(Status::undetermined, "by hand");
  return r;
}
std::string section_summary(const std::vector<compare::TransferRow>& rows) {
  const std::string md = compare::transfer_md(rows);
  const size_t at = md.find("| section |");
  return at == std::string::npos ? std::string() : md.substr(at, md.find('\n', at) - at);
}
}  // namespace

TEST(TransferSummary, JudgesWithTheErrorBars) {
  // 0.990 -> 0.995 -> 0.9951: the last step (1e-4) is inside the bars (2 x 1e-4), so no
  // direction is known there: not a turn, not monotone either: unresolved. All within 2 %.
  std::string s = section_summary({row(10, 0.990, 1e-4), row(20, 0.995, 1e-4),
                                   row(30, 0.9951, 1e-4)});
  EXPECT_NE(s.find("| yes |"), std::string::npos) << s;
  EXPECT_NE(s.find("0 of 1 (1 unresolved)"), std::string::npos) << s;
  // The same with bars of 1e-5: every step resolved, one way: monotone.
  s = section_summary({row(10, 0.990, 1e-5), row(20, 0.995, 1e-5), row(30, 0.9951, 1e-5)});
  EXPECT_NE(s.find("1 of 1 |"), std::string::npos) << s;
  // A resolved turn (up 5e-3, down 1e-3, bars 1e-5): not monotone.
  s = section_summary({row(10, 0.990, 1e-5), row(20, 0.995, 1e-5), row(30, 0.994, 1e-5)});
  EXPECT_NE(s.find("0 of 1 |"), std::string::npos) << s;
  // 0.985 is within 2 % but not with a bar of 6e-3: undetermined, not yes.
  s = section_summary({row(10, 0.985, 6e-3), row(20, 0.995, 1e-5)});
  EXPECT_NE(s.find("undetermined (0 of 2"), std::string::npos) << s;
  // A ratio without a converged reference: undetermined; one outside beyond its bar: no.
  s = section_summary({row(10, 0.99, 1e-5), row(20, 0.995, 0, false)});
  EXPECT_NE(s.find("undetermined (1 of 2 without a converged FEM)"), std::string::npos) << s;
  s = section_summary({row(10, 0.97, 1e-5), row(20, 0.995, 0, false)});
  EXPECT_NE(s.find("**no**"), std::string::npos) << s;
}

// The square packings' loaded fibre against their own continuum. The section policy matches
// E_x and G of the homogenised lattice to the material's (dem/homogenise.h), not its whole
// tensor: the square lattices are cubic (C22 = C11) with nu_xy = C12 / C22 not the material's.
// Given that tensor (material.stiffness, read from dem::match_lattice, not typed in) the FEM
// solves the continuum the DEM discretises, and the held-back clamped beam L/h = 4 at 10 rows
// is held to the goal of issue 15 on it: the deflection within 2 %, both fibre bands within
// 5 %, the top band included (0.94 against the isotropic FEM, TransferHeldBack above). The FEM's
// verdicts are undetermined by design here (the corner exponent of the orthotropic material is
// not derived: convergence.cc, rule 5), so what the test asserts about the FEM's own error is
// observed, not bounded: the last level's change is below 1e-4 of each value, 500 times inside
// the 5 % it is judged against.
TEST(TransferHeldBack, SquarePackingsMatchTheirOwnContinuum) {
  for (const char* pk : {"square", "square_centered"}) {
    Scene s = parse_scene(held_back(1, pk, 0.1), "held_back.toml");
    s.fem.refinements = 5;  // Q4, 132k DOFs: the bands' changes are below 1e-4 there
    s.fem.refinements_given = true;
    dem::resolve_calibration(s, "");
    const dem::LatticeMatch lm = dem::match_lattice(s);
    const dem::LatticeConstants& L = lm.lattice;
    // What the policy matched: E_x = E (E_b = E / E_x(lambda), exact up to round-off) and
    // G = E / (2 (1 + nu)) = 12 GPa (lambda bisected to 1e-14, so G / E to about 1e-13; 1e-9
    // leaves room for round-off); the tensor is cubic by the square lattices' symmetry.
    ASSERT_NEAR(L.Ex() / 30e9, 1.0, 1e-9);
    ASSERT_NEAR(L.G() / 12e9, 1.0, 1e-9);
    ASSERT_NEAR(L.C22 / L.C11, 1.0, 1e-12);
    s.material.stiffness = std::array<double, 4>{L.C11, L.C12, L.C22, L.C66};
    compare::CompareOptions co;
    const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), co);
    SCOPED_TRACE(std::string(pk));
    for (const char* f : {"uy_mid_mm", "sx_mid_top_band_mpa", "sx_mid_bottom_band_mpa"}) {
      ASSERT_TRUE(c.ratios.count(f)) << f;
      const fem::ConvergedMetric& m = c.fem.metrics.at(f);
      ASSERT_GE(m.rows.size(), 3u) << f;
      const double last = std::abs(m.rows.back().change / m.value);
      std::printf("  clamped_beam_4 %s 10 rows, against the lattice's C = [%.5g, %.5g, %.5g, "
                  "%.5g] GPa: %s DEM/FEM %.4f (FEM last change %.1e relative, %s)\n",
                  pk, L.C11 * 1e-9, L.C12 * 1e-9, L.C22 * 1e-9, L.C66 * 1e-9, f, c.ratios.at(f),
                  last, status_name(m.verdict.status));
      EXPECT_LT(last, 1e-4) << f;
      EXPECT_NEAR(c.ratios.at(f), 1.0, std::string(f) == "uy_mid_mm" ? 0.02 : 0.05) << f;
    }
  }
}

// The held-back scene family (issue 15): scenes the calibration policies were not chosen on,
// defined here and nowhere else, solved under the section policy against the converged FEM of
// the same body, the FEM asked at the DEM's particles (compare_case).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "compare/compare.h"
#include "compare/transfer.h"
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

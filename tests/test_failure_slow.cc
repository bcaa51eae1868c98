// Where the methods fail (issue 14), the tests over ~10 s (label slow): the clamped corner's
// rate against Williams' exponent, and the study command end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "cases/scene.h"
#include "compare/studies/failure.h"
#include "dem/homogenise.h"
#include "dem/policy.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::compare::failure;

// The clamped-free corner's stress grows as h^(lambda - 1) under uniform refinement, lambda the
// Williams exponent: the smallest root of kappa^2 + 1 + 2 kappa cos(2 lambda alpha) =
// 4 lambda^2 sin^2 alpha (derived in fem_reference/corners.cc of issue 10 and in dem/README.md)
// with alpha = pi/2, kappa = (3 - nu)/(1 + nu) = 2.2 (plane stress, nu = 0.25):
// 5.84 + 4.4 cos(pi lambda) = 4 lambda^2, lambda = 0.7811, so 1 - lambda = 0.2189. Checked here
// by hand at 0.7811 (the residual is below 1e-3 of its terms) and against the code's root.
// The FE stress at the corner vertex on self-similar meshes is A + B h^(lambda - 1) + higher
// terms, so successive differences shrink by 2^(1 - lambda) per halving. Q3 on a 2 x 1 m block
// clamped on the left, loaded on top, levels 1..6 (h = 1/2 to 1/64 m): the exponent from the
// last three levels within 10 % of Williams' (the target; the higher terms r^0.72 of the
// complex pair and r^1 fall off as h^0.94 relative, from 19 % at the coarsest levels).
TEST(Failure, ClampedCornerStressExponentWithinTenPercentOfWilliams) {
  const double lam = 0.7811;
  const double f = 2.2 * 2.2 + 1.0 + 2.0 * 2.2 * std::cos(M_PI * lam) - 4.0 * lam * lam;
  EXPECT_LT(std::abs(f), 1e-3 * 4.0 * lam * lam);
  EXPECT_NEAR(williams_exponent(0.25, false), lam, 1e-4);
  Scene s = test::fixed_beam_scene(0.1);
  s.geometry = {2.0, 1.0, 1.0};
  s.supports[static_cast<int>(Edge::right)] = SupportKind::none;
  const CornerSeries c = corner_series(s, 3, 1, 6);
  ASSERT_EQ(c.exponent.size(), 4u);
  EXPECT_NEAR(c.williams, 1.0 - lam, 1e-4);
  EXPECT_NEAR(c.exponent.back(), c.williams, 0.1 * c.williams);
  // The stress grows without bound: every halving raises it.
  for (size_t k = 1; k < c.sx.size(); ++k) EXPECT_GT(c.sx[k], c.sx[k - 1]);
}

// The same corner in particle size. A window of side d at the corner averages K r^(lambda - 1)
// to K' d^(lambda - 1) + (regular part), so the DEM's corner extreme cannot converge as the
// particles shrink; if the lattice carries the continuum's corner field it grows at the
// continuum's rate, so DEM / FEM at the same window tends to a constant: log2 of its change per
// halving (the DEM's exponent minus the FEM's) within 10 % of Williams' 1 - lambda (the issue's
// tolerance for the corner exponent), at d = 0.025, 0.0125, 0.00625 m (6.5k to 51k particles;
// from 0.1 m the ratio still climbs, 1.08 -> 1.17 -> 1.21). The FEM (adaptive Q3, its corner
// cells finer than the windows) must itself grow at Williams' rate there: its exponent from
// successive differences within the same 10 %. Every window value at the corner is
// undetermined on the FEM side (integrable, not bounded by the study), never converged.
TEST(Failure, DemCornerExtremeGrowsAtTheContinuumsRate) {
  const DemCornerSeries c = dem_corner_series({0.025, 0.0125, 0.00625});
  ASSERT_EQ(c.points.size(), 3u);
  const double w = 1.0 - williams_exponent(0.25, false);
  for (const DemCornerPoint& p : c.points) {
    ASSERT_TRUE(p.refused.empty()) << p.refused;
    EXPECT_EQ(p.at.x, 0.0);  // the extreme sits at the clamped-free corner particle
    EXPECT_EQ(p.at.y, 1.0);
    EXPECT_NE(p.fem_verdict.status, Status::converged) << p.spacing;
    EXPECT_NE(p.fem_verdict.status, Status::exact) << p.spacing;
  }
  for (size_t k = 1; k < c.points.size(); ++k) {
    EXPECT_GT(c.points[k].dem, c.points[k - 1].dem);  // no convergence: every halving raises it
    EXPECT_LE(std::abs(c.ratio_exponent[k - 1]), 0.1 * w) << k;
  }
  EXPECT_NEAR(c.fem_difference_exponent.back(), w, 0.1 * w);
}

// Solver limits. A backward-stable direct solve leaves a forward error of at most kappa times
// its backward error, and Cholesky's backward error is a few eps: so the change one step of
// iterative refinement makes (the first solve's forward error, to first order) stays below
// 10 kappa eps, for the DEM's static solve and the FEM's finest level alike, while the refined
// backward error stays at round-off (the solves refuse above 1e-10). The explicit run at the
// optimal damping takes at most 1.5 N_opt steps (the heavy-ball prediction from the spectrum;
// the 1.5 as in StepsAtTheOptimalDampingWithinOneAndAHalfTimesTheSpectralEstimate), N_opt
// itself growing as sqrt(kappa): from L/h = 2 to 6 kappa(M^-1 K) grows about 26-fold.
TEST(FailureSolver, RefinementChangeBelowTheRoundOffFloorAndStepsFollowTheSpectrum) {
  const double eps = std::numeric_limits<double>::epsilon();
  std::vector<SolverLimitPoint> pts;
  for (double lh : {2.0, 6.0}) pts.push_back(solver_limit_point(lh, 1e8, ""));
  for (const SolverLimitPoint& p : pts) {
    ASSERT_TRUE(p.refused.empty()) << p.refused;
    EXPECT_LE(p.dem_backward_error, 1e-14) << p.slenderness;
    EXPECT_LE(p.dem_refinement_change, 10 * p.dem_condition * eps) << p.slenderness;
    EXPECT_LE(p.fem_backward_error, 1e-14) << p.slenderness;
    EXPECT_LE(p.fem_refinement_change, 10 * p.fem_condition * eps) << p.slenderness;
    ASSERT_TRUE(p.explicit_ran) << p.explicit_note;
    EXPECT_EQ(p.explicit_outcome, bbm::dem::Outcome::converged) << p.explicit_note;
    EXPECT_LE(p.explicit_steps, 1.5 * p.n_opt) << p.slenderness;
  }
  EXPECT_GT(pts[1].kappa, 10 * pts[0].kappa);  // the bound is held over a 26-fold kappa
}

// `bbm study --failure NAME --quick` writes its files; an unknown study is bad input (exit 2,
// one line naming the option).
TEST(FailureStudy, QuickCornerWritesItsFilesAndAnUnknownNameExits2) {
  const std::filesystem::path dir = test::fresh_dir("bbm_failure_study_");
  const std::string base = std::string(BBM_CLI) + " study --quick --out " + dir.string();
  EXPECT_EQ(std::system((base + " --failure corner > /dev/null 2>&1").c_str()), 0);
  for (const char* ext : {"json", "csv", "svg", "md"})
    EXPECT_TRUE(std::filesystem::exists(dir / (std::string("corner.") + ext))) << ext;
  EXPECT_NE(test::slurp(dir / "corner.json").find("\"williams_lambda\""), std::string::npos);
  const std::string err = (dir / "err").string();
  const int st = std::system((base + " --failure nope > /dev/null 2>" + err).c_str());
  EXPECT_EQ(WEXITSTATUS(st), 2);
  const std::string e = test::slurp(err);
  EXPECT_NE(e.find("--failure"), std::string::npos) << e;
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1) << e;
}

// DEM resolution in slenderness: as L/h grows the beam is bending-dominated (the shear share of
// a clamped beam's midspan deflection is 4 (E/G) / (kappa (L/h)^2), the clamps' local effect
// O(h/L)), so DEM/FEM of the midspan deflection tends to EI_FEM / EI_DEM. The DEM's bending
// stiffness is its lattice's: E_x (the homogenised lattice, dem/README.md "Homogenisation")
// times the discrete section's second moment f_I H^3 / 12 (rows of centres from edge to edge,
// H = h), so the limit is 1 / ((E_x / E) f_I), known without the FEM or a DEM beam solve. Its
// approach is O(h/L) or faster, so the gap at least halves per doubling of L/h; a wrong limit
// would leave a gap that stops shrinking. (Measured here: L/h = 25, 50, 100 give gaps of
// 0.0021, 0.00063, 0.00020 to the limit 0.868.)
TEST(FailureResolution, SlenderBeamsTendToTheLatticeBendingStiffness) {
  const double lam = bbm::dem::table2_lambda(Packing::square_centered);
  const double ex = bbm::dem::lattice_constants(Packing::square_centered, lam, 1.0, 0.4).Ex();
  const double fi =
      bbm::dem::strip_factors(Packing::square_centered, lam, 10, 0.4, 0.0, 1.0, 1.0).f_I;
  const double limit = 1.0 / (ex * fi);
  std::vector<double> gap;
  for (double lh : {12.0, 24.0, 48.0}) {
    ResolutionPoint p{"slenderness", Packing::square_centered, 10, lh, lam};
    solve_resolution_point(p, "");
    ASSERT_TRUE(p.refused.empty()) << p.refused;
    ASSERT_TRUE(p.values.count("uy_mid_mm"));
    EXPECT_TRUE(p.values.at("uy_mid_mm").verdict.gateable()) << lh;
    gap.push_back(std::abs(p.values.at("uy_mid_mm").ratio - limit));
  }
  EXPECT_LT(gap[1], 0.5 * gap[0]);
  EXPECT_LT(gap[2], 0.5 * gap[1]);
}

// Every failure study that the README says draws a PNG draws one: the resolution and solver
// studies (quick) write NAME.json, .csv, .svg, .md and, where Debian's python3 has matplotlib,
// NAME.png (a PNG by its 8-byte signature). Without matplotlib the command says why instead.
TEST(FailureStudies, ResolutionAndSolverWriteTheirPng) {
  const bool mpl = std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") == 0;
  for (const char* name : {"solver", "resolution"}) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      (std::string("bbm_png_") + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ostringstream out;
    ASSERT_EQ(run_failure_study(name, dir.string(), true, out), 0) << name;
    for (const char* ext : {"json", "csv", "svg", "md"})
      EXPECT_TRUE(std::filesystem::exists(dir / (std::string(name) + "." + ext))) << name << ext;
    const std::filesystem::path png = dir / (std::string(name) + ".png");
    if (!mpl) {
      EXPECT_NE(out.str().find("PNG skipped"), std::string::npos) << out.str();
      continue;
    }
    ASSERT_TRUE(std::filesystem::exists(png)) << out.str();
    std::ifstream f(png, std::ios::binary);
    char sig[8] = {};
    f.read(sig, 8);
    EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
  }
}

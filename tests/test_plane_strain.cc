// Plane strain in every calibration (issue 26; dem/README.md, "Calibration policies").
//
// In plane strain (eps_zz = 0) the in-plane law is plane stress's with E' = E / (1 - nu^2),
// nu' = nu / (1 - nu) and the same G = E / (2 (1 + nu)) (eliminate sigma_zz = nu (sigma_xx +
// sigma_yy) from Hooke's law). `lattice` and `section` match those; the hexagonal lattice's
// nu_xy = (1 - rho) / (3 + rho), rho = lambda^2 in (0, 4], lies in (-3/7, 1/3), so it reaches
// nu' only for nu <= 1/4 and is refused above; the square packings match E' and G at any nu.
// `paper` and `column` calibrate on E alone and are warned with the factor 1 / (1 - nu^2).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cases/errors.h"
#include "cases/scene.h"
#include "compare/compare.h"
#include "compare/studies/transfer.h"
#include "dem/diagnostics.h"
#include "dem/homogenise.h"
#include "dem/policy.h"
#include "test_util.h"

namespace bbm {
namespace {

Scene scene(const std::string& file, double nu, const std::string& packing,
            const std::string& policy = "section") {
  std::vector<Override> o{parse_override("material.poisson=" + std::to_string(nu)),
                          parse_override("dem.packing=\"" + packing + "\"")};
  if (policy == "paper") {
    o.push_back(parse_override("dem.calibration=\"paper\""));
    o.push_back(parse_override("dem.lambda=0.715"));
  } else {
    o.push_back(parse_override("dem.calibration=\"" + policy + "\""));
  }
  Scene s = load_scene(std::string(BBM_SOURCE_DIR) + "/tests/scenes/" + file, o);
  return s;
}

bool has_warning(const std::vector<std::string>& w, const std::string& part) {
  for (const std::string& x : w)
    if (x.find(part) != std::string::npos) return true;
  return false;
}

// The match in plane strain: the lattice's E_x is E' = E / (1 - nu^2); the hexagonal nu_xy is
// nu' = nu / (1 - nu) (nu = 0.2: 0.25); the square packings' G is E / (2 (1 + nu)) (E' and nu'
// give the same G). Exact to the bisection's 1e-9.
TEST(PlaneStrain, LatticeMatchesThePlaneStrainModuli) {
  const double E = 30e9;
  for (double nu : {0.2, 0.3, 0.45})
    for (const char* pk : {"square", "square_centered", "hexagonal"}) {
      if (std::string(pk) == "hexagonal" && nu > 0.25) continue;
      Scene s = scene("plane_strain_fixed_beam.toml", nu, pk);
      const dem::LatticeMatch m = dem::match_lattice(s);
      EXPECT_NEAR(m.lattice.Ex() / (E / (1 - nu * nu)), 1.0, 1e-9) << pk << " " << nu;
      if (std::string(pk) == "hexagonal")
        EXPECT_NEAR(m.lattice.nu_xy(), nu / (1 - nu), 1e-9) << nu;
      else
        EXPECT_NEAR(m.lattice.G() / (E / (2 * (1 + nu))), 1.0, 1e-9) << pk << " " << nu;
      EXPECT_NE(m.plane.find("plane strain"), std::string::npos);
    }
}

// Above nu = 1/4 no lambda gives the hexagonal lattice nu' (> 1/3): refused, the message names
// the range and the packings that can take the scene.
TEST(PlaneStrain, HexagonalBeyondItsRangeIsRefusedClearly) {
  for (double nu : {0.3, 0.45}) {
    Scene s = scene("plane_strain_cantilever.toml", nu, "hexagonal");
    try {
      dem::resolve_calibration(s, "");
      ADD_FAILURE() << "not refused at nu = " << nu;
    } catch (const InputError& e) {
      const std::string w = e.what();
      EXPECT_EQ(e.key(), "dem.calibration");
      EXPECT_NE(w.find("(-3/7, 1/3)"), std::string::npos) << w;
      EXPECT_NE(w.find("nu' = nu / (1 - nu)"), std::string::npos) << w;
      EXPECT_NE(w.find("\"square\""), std::string::npos) << w;
    }
  }
}

// paper and column do not see the plane: warned with E' / E = 1 / (1 - nu^2) (nu = 0.3:
// 1.099) where that exceeds 1 %, silent where it does not (nu = 0.05: 1.0025). The square
// packings under section at nu = 0.45 (nu' = 0.82) are warned with the measured error; at
// nu = 0.3 (nu' = 0.43, within the goal) and the hexagonal at 0.2 (nu' reached) they are not.
TEST(PlaneStrain, PoliciesThatCannotSeeThePlaneWarn) {
  const std::string f = "plane_strain_fixed_beam.toml";
  EXPECT_TRUE(has_warning(dem::plane_warnings(scene(f, 0.3, "square_centered", "paper")),
                          "1 / (1 - nu^2) = 1.099"));
  EXPECT_TRUE(dem::plane_warnings(scene(f, 0.05, "square_centered", "paper")).empty());
  Scene col = scene(f, 0.3, "square", "section");
  col.dem.calibration = CalibrationPolicy::column;
  EXPECT_TRUE(has_warning(dem::plane_warnings(col), "does not see fem.plane"));
  for (const char* pk : {"square", "square_centered"}) {
    EXPECT_TRUE(has_warning(dem::plane_warnings(scene(f, 0.45, pk)), "cannot reach nu'")) << pk;
    EXPECT_TRUE(dem::plane_warnings(scene(f, 0.3, pk)).empty()) << pk;
  }
  EXPECT_TRUE(dem::plane_warnings(scene(f, 0.2, "hexagonal")).empty());
}

// DEM/FEM of the deflection within the 2 % goal (the issue's) at 10 rows, section policy, on
// the plane-strain fixed beam (midspan) and cantilever (tip), wherever the packing reaches the
// match without a warning: square packings at nu = 0.2 and 0.3, hexagonal at 0.2. The ratio's
// verdict must be gateable (the FEM's bar is 1e-3 by the scenes' fem.tolerance).
TEST(PlaneStrain, DeflectionWithinTwoPercentWhereTheMatchHolds) {
  compare::CompareOptions o;
  o.fem_cache_dir = test::fresh_dir("plane_strain_fem").string();
  for (const char* file : {"plane_strain_fixed_beam.toml", "plane_strain_cantilever.toml"})
    for (double nu : {0.2, 0.3})
      for (const char* pk : {"square", "square_centered", "hexagonal"}) {
        if (std::string(pk) == "hexagonal" && nu > 0.25) continue;
        Scene s = scene(file, nu, pk);
        dem::resolve_calibration(s, "");
        const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), o);
        const std::string k = compare::deflection_metric(s);
        ASSERT_TRUE(c.ratios.count(k)) << file;
        const std::string where = std::string(file) + " " + pk + " nu = " + std::to_string(nu);
        EXPECT_NEAR(c.ratios.at(k), 1.0, 0.02) << where;
        EXPECT_TRUE(c.ratio_verdicts.at(k).gateable()) << where;
      }
}

}  // namespace
}  // namespace bbm

namespace bbm {
namespace {

// The same beam in plane stress, clamped both ends, L/h = span / 0.5, under a policy.
Scene stress_beam(double nu, double span, const std::string& policy, bool with_form = true) {
  Scene s = load_scene(std::string(BBM_SOURCE_DIR) + "/tests/scenes/plane_strain_fixed_beam.toml",
                       {parse_override("material.poisson=" + std::to_string(nu)),
                        parse_override("geometry.width=" + std::to_string(span)),
                        parse_override("fem.plane=\"stress\""),
                        parse_override("dem.calibration=\"" + policy + "\""),
                        parse_override("dem.lambda=0.715")});
  if (with_form) s.analytic = AnalyticKind::fixed_beam_uniform;
  return s;
}

}  // namespace

// paper and column do not see nu: in plane stress it moves the continuum's deflection through
// G = E / (2 (1 + nu)) alone. By hand, Timoshenko clamped both ends under q: delta_s / delta_b =
// (q L^2 / (8 kappa G A)) / (q L^4 / (384 E I)) = 4 (E / G) (h / L)^2 / kappa. At L/h = 2 and
// the paper's nu = 0.25 (E / G = 2.5): 4 * 2.5 / 4 / (5/6) = 3, a shear share of 3/4; nu = 0.45
// scales delta_s by 1.45 / 1.25 = 1.16, so the deflection by 1 + 0.75 * 0.16 = 1.12: "about
// 12 %". At L/h = 6 and nu = 0.22 the share is 1/4 and the change 0.25 * 0.024 = 0.6 %: silent.
// Without a closed form the largest coefficient (4) gives an upper estimate: "up to 12 %"; a
// cantilever without one takes a uniform load's 8 / (2 * 12) = 1/3 (the larger of its cases):
// at L/h = 2, r = (1/3) 2.5 / 4 / (5/6) = 1/4, a share of 1/5, 0.2 * 0.16 = "up to 3.2 %".
TEST(PlaneStress, PaperAndColumnWarnWhereNuMovesTheContinuum) {
  const auto w = [](const Scene& s) { return dem::plane_warnings(s); };
  EXPECT_TRUE(has_warning(w(stress_beam(0.45, 1.0, "paper")), "about 12 % larger"));
  EXPECT_TRUE(has_warning(w(stress_beam(0.45, 1.0, "paper")), "about 75 % of this scene"));
  EXPECT_TRUE(has_warning(w(stress_beam(0.45, 1.0, "paper", false)), "up to 12 % larger"));
  EXPECT_TRUE(has_warning(w(stress_beam(0.05, 1.0, "paper")), "about 12 % smaller"));
  Scene cantilever = stress_beam(0.45, 1.0, "paper", false);
  cantilever.supports[static_cast<int>(Edge::right)] = SupportKind::none;
  EXPECT_TRUE(has_warning(w(cantilever), "up to 3.2 % larger"));
  EXPECT_TRUE(w(stress_beam(0.22, 3.0, "paper")).empty());
  EXPECT_TRUE(w(stress_beam(0.25, 1.0, "paper")).empty());
  EXPECT_TRUE(w(stress_beam(0.45, 1.0, "section")).empty());  // matches E and G
}

// The warning's figure is the continuum's own: the converged FEM deflection of the L/h = 2 beam
// at nu = 0.45 over that at nu = 0.25. Plane elasticity is not Timoshenko's beam (the clamped
// faces restrain the Poisson contraction, the load spreads through a deep section), so the
// measured change is held to the estimate's size, 12 %, within a third of it: the estimate
// names the effect's size, not its third digit.
TEST(PlaneStress, TheWarnedChangeIsTheContinuumsOwn) {
  compare::CompareOptions o;
  o.run_dem = false;
  double uy[2];
  int k = 0;
  for (double nu : {0.25, 0.45}) {
    Scene s = stress_beam(nu, 1.0, "paper");
    s.fem.tolerance = 1e-3;
    const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), o);
    ASSERT_TRUE(c.fem.metrics.count("uy_mid_mm"));
    uy[k++] = c.fem.metrics.at("uy_mid_mm").value;
  }
  const double change = uy[1] / uy[0] - 1.0;
  EXPECT_GT(change, 0.12 * 2.0 / 3.0) << change;
  EXPECT_LT(change, 0.12 * 4.0 / 3.0) << change;
}

}  // namespace bbm

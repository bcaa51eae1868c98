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

// FEM reference, fast checks: material constants by hand, and the sampler on fields whose
// averages, values and resultants are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <utility>

#include "fem_reference/fem.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::fem;

// E = 30 GPa, nu = 0.25: mu = E / (2 (1 + nu)) = 12 GPa; plane strain lambda =
// E nu / ((1 + nu)(1 - 2 nu)) = 12 GPa; plane stress lambda* = 2 lambda mu / (lambda + 2 mu)
// = 2 * 12 * 12 / 36 = 8 GPa. And nu = 0.3, E = 210 GPa: mu = 80.769 GPa, lambda = 121.154 GPa,
// lambda* = 90.476 GPa (= E nu / (1 - nu^2)).
TEST(Fem, LameConstantsByHand) {
  const Lame s = lame(30e9, 0.25, false), e = lame(30e9, 0.25, true);
  EXPECT_NEAR(s.mu, 12e9, 1e-3);
  EXPECT_NEAR(e.mu, 12e9, 1e-3);
  EXPECT_NEAR(e.lambda, 12e9, 1e-3);
  EXPECT_NEAR(s.lambda, 8e9, 1e-3);
  const Lame s2 = lame(210e9, 0.3, false);
  EXPECT_NEAR(s2.lambda, 210e9 * 0.3 / (1 - 0.09), 1.0);
  EXPECT_NEAR(s2.mu, 210e9 / 2.6, 1.0);
}

namespace {

// A CellField on [0, 3] x [0, 2] (3 x 2 unit cells, Q2) holding the closed-form fields
//   sigma_xx = 2 + 3 x - y, sigma_yy = 5, tau_xy = x y, u_x = x, u_y = -y^2,
// all in Q2, so the Lagrange representation is exact.
CellField synthetic() {
  CellField f;
  f.degree = 2;
  const double g[3] = {0.5 - std::sqrt(15.0) / 10, 0.5, 0.5 + std::sqrt(15.0) / 10};
  f.nodes.assign(g, g + 3);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) {
      f.box.push_back({double(i), double(i + 1), double(j), double(j + 1)});
      for (int comp = 0; comp < kComponents; ++comp)
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a) {
            const double x = i + g[a], y = j + g[b];
            const double v[kComponents] = {x, -y * y, 2 + 3 * x - y, 5.0, x * y};
            f.values.push_back(v[comp]);
          }
    }
  return f;
}

}  // namespace

TEST(Fem, SamplerPointValuesAreExact) {
  const Sampler s(synthetic(), 0.5);
  for (auto [x, y] : {std::pair{0.3, 0.2}, {1.0, 1.0}, {2.9, 1.7}, {3.0, 2.0}}) {
    const auto st = s.stress(x, y);
    EXPECT_NEAR(st[0], 2 + 3 * x - y, 1e-12);
    EXPECT_NEAR(st[1], 5.0, 1e-12);
    EXPECT_NEAR(st[2], x * y, 1e-12);
    EXPECT_NEAR(s.displacement(x, y)[1], -y * y, 1e-12);
  }
}

// A disc inside the body: the mean of a linear field is its centre value (the first moments of
// a disc about its centre vanish), and the mean of x y is cx cy for the same reason. The
// area is pi r^2. Discs placed across cell edges and corners. Tolerance 1e-10.
TEST(Fem, DiscAverageOfLinearFieldsIsTheCentreValue) {
  const Sampler s(synthetic(), 1.0);
  for (auto [cx, cy, r] : {std::tuple{1.0, 1.0, 0.4}, {1.5, 0.6, 0.3}, {2.2, 1.05, 0.07}}) {
    double area = 0;
    const auto avg = s.disc_average(cx, cy, r, &area);
    EXPECT_NEAR(area, M_PI * r * r, 1e-10 * r * r);
    EXPECT_NEAR(avg[0], 2 + 3 * cx - cy, 1e-10);
    EXPECT_NEAR(avg[1], 5.0, 1e-10);
    EXPECT_NEAR(avg[2], cx * cy, 1e-10);
  }
}

// A disc centred on the left edge is clipped to a half disc: area pi r^2 / 2, centroid
// x = 4 r / (3 pi), so the mean of sigma_xx is 2 + 3 * 4 r / (3 pi) - cy.
TEST(Fem, DiscAverageClippedByTheBoundary) {
  const Sampler s(synthetic(), 1.0);
  const double r = 0.3, cy = 0.8;
  double area = 0;
  const auto avg = s.disc_average(0.0, cy, r, &area);
  EXPECT_NEAR(area, 0.5 * M_PI * r * r, 1e-10);
  EXPECT_NEAR(avg[0], 2 + 4 * r / M_PI - cy, 1e-10);
}

// Section at x: N = b int sigma_xx dy = b (2 (2 + 3 x) - 2) over y in [0, 2];
// M = -b int sigma_xx (y - 1) dy = -b int (-(y - 1)) (y - 1) dy = b * 2/3;
// V = b int x y dy = b x * 2. Thickness b = 0.5. On a cell edge (x = 1) both sides agree.
TEST(Fem, SectionResultantsByHand) {
  const Sampler s(synthetic(), 0.5);
  for (double x : {0.4, 1.0, 2.5}) {
    const auto R = s.section_at_x(x);
    EXPECT_NEAR(R.N, 0.5 * (2 * (2 + 3 * x) - 2), 1e-12);
    EXPECT_NEAR(R.M, 0.5 * 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(R.V, 0.5 * 2 * x, 1e-12);
  }
  EXPECT_NEAR(s.mean_uy_along(2.0), -4.0, 1e-12);
}

// -------------------------------------------------------------------------------------------
// material.stiffness: the FEM with an orthotropic plane-stress stiffness C (Voigt, engineering
// shear), (sigma_xx, sigma_yy, tau_xy) = C (eps_xx, eps_yy, gamma_xy).

namespace {

// A 2 x 1 block on rollers (left holds u_x, bottom holds u_y), uniform tractions s_x on the
// right edge and s_y on the top (thickness 1: line load = traction).
Scene roller_block(double sx, double sy) {
  Scene s;
  s.file = s.name = "block";
  s.geometry = {2.0, 1.0, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.supports[static_cast<int>(Edge::left)] = SupportKind::roller_y;
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::roller_x;
  s.loads[static_cast<int>(Edge::right)] = {true, {sx, 0.0}, false};
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, sy}, false};
  return s;
}

// The round-off a level's values carry: K is assembled in floating point, and a relative
// perturbation of a few eps per entry moves x by up to cond(K) eps (plane_elasticity_solve.cc);
// 100 covers the number of terms summed per entry (the element's quadrature points).
double roundoff(const LevelSolution& l) { return 100 * l.condition_estimate * 2.22e-16; }

}  // namespace

// Uniform stress (s_x, s_y, 0) is the exact solution on the roller block: it is in equilibrium,
// gives the edge tractions, and the rollers carry no shear. Its strain is C^-1 sigma, by hand
// for the orthotropic 2 x 2 normal block (det = C11 C22 - C12^2):
//   eps_xx = (C22 s_x - C12 s_y) / det,  eps_yy = (C11 s_y - C12 s_x) / det,
// and u = (eps_xx x, eps_yy y) is linear, which Q1 holds exactly: u(W, H) = (eps_xx W, eps_yy H)
// to round-off, and the recovered stress is (s_x, s_y, 0) everywhere. C22 != C11 so an exchange
// of the axes would show.
TEST(Fem, OrthotropicBlockStrainIsCInverseSigma) {
  const double C11 = 3.1e10, C12 = 5.6e9, C22 = 2.0e10, C66 = 1.2e10;
  const double sx = 4e6, sy = -3e6;
  Scene s = roller_block(sx, sy);
  s.material.stiffness = std::array<double, 4>{C11, C12, C22, C66};
  SolveOptions o;
  o.degree = 1;
  const LevelSolution l = solve_level(s, 2, o);
  const double det = C11 * C22 - C12 * C12;
  const double exx = (C22 * sx - C12 * sy) / det, eyy = (C11 * sy - C12 * sx) / det;
  const double tol = roundoff(l);
  ASSERT_TRUE(tol > 0 && tol < 1e-8);
  const auto u = l.sampler.displacement(2.0, 1.0);
  EXPECT_NEAR(u[0], exx * 2.0, tol * std::abs(exx * 2.0));
  EXPECT_NEAR(u[1], eyy * 1.0, tol * std::abs(eyy));
  for (const auto& [x, y] : std::initializer_list<std::pair<double, double>>{
           {0.3, 0.7}, {1.0, 0.5}, {1.9, 0.1}}) {
    const auto sig = l.sampler.stress(x, y);
    EXPECT_NEAR(sig[0], sx, tol * std::abs(sx));
    EXPECT_NEAR(sig[1], sy, tol * std::abs(sx));
    EXPECT_NEAR(sig[2], 0.0, tol * std::abs(sx));
  }
  // The isotropic solve of the same block gives the other strain (E, nu: eps_xx = (s_x - nu
  // s_y) / E), so the key is what was solved.
  const LevelSolution iso = solve_level(roller_block(sx, sy), 2, o);
  EXPECT_NEAR(iso.sampler.displacement(2.0, 1.0)[0], (sx - 0.25 * sy) / 30e9 * 2.0,
              roundoff(iso) * std::abs(sx / 30e9 * 2.0));
}

// Rotational consistency: the isotropic material as a stiffness, C11 = C22 = lambda* + 2 mu,
// C12 = lambda*, C66 = mu = (C11 - C12) / 2 (E = 30 GPa, nu = 0.25, plane stress: lambda* = 8
// GPa, mu = 12 GPa, Fem.LameConstantsByHand), solves the same problem as E and nu (the two
// bilinear forms agree in exact arithmetic, plane_elasticity_internal.h "Law"): the fixed beam's whole
// field (Q2, bending and shear, clamped corners) agrees to the round-off of the solves.
TEST(Fem, IsotropicStiffnessReproducesTheLameSolve) {
  Scene s = bbm::test::fixed_beam_scene();
  SolveOptions o;
  o.degree = 2;
  const LevelSolution a = solve_level(s, 2, o);
  s.material.stiffness = std::array<double, 4>{32e9, 8e9, 32e9, (32e9 - 8e9) / 2};
  const LevelSolution b = solve_level(s, 2, o);
  const CellField &fa = a.sampler.field(), &fb = b.sampler.field();
  ASSERT_EQ(fa.values.size(), fb.values.size());
  const double tol = std::max(roundoff(a), roundoff(b));
  ASSERT_TRUE(tol > 0 && tol < 1e-6);
  const int n = (fa.degree + 1) * (fa.degree + 1);
  for (int c = 0; c < kComponents; ++c) {
    double scale = 0, diff = 0;
    for (int cell = 0; cell < fa.cells(); ++cell)
      for (int q = 0; q < n; ++q) {
        const size_t i = (static_cast<size_t>(cell) * kComponents + c) * n + q;
        scale = std::max(scale, std::abs(fa.values[i]));
        diff = std::max(diff, std::abs(fa.values[i] - fb.values[i]));
      }
    EXPECT_GT(scale, 0.0) << c;
    EXPECT_LE(diff, tol * scale) << "component " << c;
  }
}

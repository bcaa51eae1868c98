// FEM reference verification (label accuracy): convergence rates on a manufactured solution,
// the patch test of the column, the fixed beam against beam theory and statics.
#include <gtest/gtest.h>

#include <cmath>

#include "cases/analytic.h"
#include "fem_reference/fem.h"

using namespace bbm;
using namespace bbm::fem;

// Smooth manufactured solution: ||u - u_h||_L2 = O(h^(p+1)), |u - u_h|_H1 = O(h^p). Observed
// orders from the last two levels, each within 0.1 of theory (issue 4).
TEST(FemAccuracy, ManufacturedSolutionRates) {
  const int levels[4] = {0, 6, 5, 4};
  for (int p = 1; p <= 3; ++p) {
    const ManufacturedErrors e = manufactured_study(p, levels[p]);
    const size_t n = e.h.size();
    const double l2 = std::log(e.l2[n - 2] / e.l2[n - 1]) / std::log(2.0);
    const double h1 = std::log(e.h1[n - 2] / e.h1[n - 1]) / std::log(2.0);
    EXPECT_NEAR(l2, p + 1, 0.1) << "p = " << p;
    EXPECT_NEAR(h1, p, 0.1) << "p = " << p;
  }
}

namespace {

Scene column_with_rollers() {
  Scene s;
  s.file = "column";
  s.geometry = {1.0, 2.0, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::roller_x;  // u_y = 0
  s.supports[static_cast<int>(Edge::left)] = SupportKind::roller_y;    // u_x = 0
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, -15e6}, true};
  s.analytic = AnalyticKind::axial;
  return s;
}

Scene fixed_beam() {
  return load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
}

}  // namespace

// Patch test: rollers let the column shorten and widen freely, so the exact solution is
// uniform stress sigma_yy = -F / A, u_y = -F y / (E A), u_x = nu F x / (E A) (plane stress),
// which Q1 and up represent exactly: 1e-10 relative.
TEST(FemAccuracy, ColumnPatchTest) {
  const Scene s = column_with_rollers();
  for (int degree : {1, 2}) {
    SolveOptions o;
    o.degree = degree;
    const LevelSolution ls = solve_level(s, 1, o);
    const double F = 15e6, A = 1.0, E = 30e9, nu = 0.25;
    for (auto [x, y] : {std::pair{0.2, 0.3}, {1.0, 2.0}, {0.5, 1.7}}) {
      const auto u = ls.sampler.displacement(x, y);
      const auto st = ls.sampler.stress(x, y);
      EXPECT_NEAR(u[1], -F * y / (E * A), 1e-10 * F * 2 / (E * A));
      EXPECT_NEAR(u[0], nu * F * x / (E * A), 1e-10 * F * 2 / (E * A));
      EXPECT_NEAR(st[1], -F / A, 1e-10 * F / A);
      EXPECT_NEAR(st[0], 0.0, 1e-10 * F / A);
      EXPECT_NEAR(st[2], 0.0, 1e-10 * F / A);
    }
    EXPECT_NEAR(ls.sampler.mean_uy_along(2.0), -axial_reference_displacement(s),
                1e-10 * axial_reference_displacement(s));
  }
}

// The fixed beam: the midspan deflection converges (the study reaches 1e-4 relative) and lies
// between Euler-Bernoulli q L^4 / (384 E I) and Timoshenko (+ q L^2 / (8 kappa G A)). A plane
// model clamped over the whole end face also holds the end sections' warping and the shear
// strain at the wall, which Timoshenko's beam leaves free, so it is slightly stiffer: within 2 %
// of Timoshenko, below it. Statics of the symmetric half beam: the section shear at L/4 is
// q L / 4, and the end and midspan moments add up to q L^2 / 8 (each alone is indeterminate;
// beam theory's q L^2 / 12 and q L^2 / 24 are not a plane-model property). Richardson values,
// 1e-4 and 1e-3 relative (the end moment integrates the singular corner stresses, which
// converge more slowly).
TEST(FemAccuracy, FixedBeamAgainstBeamTheoryAndStatics) {
  Scene s = fixed_beam();
  s.fem.tolerance = 1e-4;  // the scene ships 1e-3
  SolveOptions o;
  const Study st = converge(
      s, o, [&](const Sampler& smp) { return standard_metrics(s, smp); }, {"uy_mid_mm"}, 0);
  ASSERT_TRUE(st.reached_tolerance);
  const ConvergedMetric& w = st.metrics.at("uy_mid_mm");
  ASSERT_EQ(w.verdict.status, Status::converged) << w.verdict.reason;
  EXPECT_LE(w.verdict.error_estimate, 1e-4 * std::abs(w.value));
  const auto an = analytic_metrics(s);
  const double eb = std::abs(an.at("uy_mid_eb_mm")), timo = std::abs(an.at("uy_mid_mm"));
  const double fem = std::abs(w.value), e = w.verdict.error_estimate;
  EXPECT_GT(fem - e, eb);
  EXPECT_LT(fem + e, timo);
  EXPECT_LT((timo - fem) / timo, 0.02);
  // The section resultants are weak-form cuts (fem.h, section_balanced): discrete equilibrium,
  // so statics holds to round-off, within the estimate each carries.
  const double q = 250e3, L = 6.0;
  const ConvergedMetric& v = st.metrics.at("v_quarter_kn");
  EXPECT_NEAR(v.value, q * L / 4 * 1e-3, std::max(v.verdict.error_estimate, 1e-9 * q * L / 4e3));
  const double m_sum = st.metrics.at("m_mid_knm").value + st.metrics.at("m_end_knm").value;
  EXPECT_NEAR(m_sum, q * L * L / 8 * 1e-3, 1e-3 * q * L * L / 8e3);
}

// The global sigma_x maximum sits at a clamped corner, where plane elasticity is singular: the
// study must flag it (with the evidence: exponent and location), and not the deflection.
TEST(FemAccuracy, CornerStressIsFlaggedSingular) {
  const Scene s = fixed_beam();
  SolveOptions o;
  // Level 5: |tau_xy|'s exponents at levels 3-4 are -0.39, -0.23 (not yet within 0.15 of
  // -0.22 twice); at 4-5, -0.23, -0.20.
  Scene capped = s;
  capped.fem.refinements = 5;
  capped.fem.refinements_given = true;
  capped.fem.tolerance = 1e-4;  // the scene ships 1e-3: keep the study to level 5
  const Study st = converge(
      capped, o, [&](const Sampler& smp) { return standard_answers(capped, smp); },
      {"uy_max_mm"}, 0);
  // Singular means growth at the corner's Williams rate h^(lambda - 1), lambda = 0.7811 (plane
  // stress, nu = 0.25; fem_reference/corners.cc), with the extreme at a clamped corner.
  for (const char* k : {"sx_max_mpa", "txy_abs_mpa"}) {
    const Verdict& v = st.metrics.at(k).verdict;
    ASSERT_EQ(v.status, Status::singular) << k << ": " << v.reason;
    EXPECT_NEAR(v.expected_exponent, 0.7811 - 1, 1e-4);
    EXPECT_NEAR(v.observed_exponent, v.expected_exponent, 0.15);
    EXPECT_TRUE((v.location.x == 0.0 || v.location.x == 6.0) &&
                (v.location.y == 0.0 || v.location.y == 1.0))
        << v.location.x << ", " << v.location.y;
  }
  EXPECT_NE(st.metrics.at("uy_max_mm").verdict.status, Status::singular);
  EXPECT_NE(st.metrics.at("sx_mid_bottom_mpa").verdict.status, Status::singular);
}

// Uniform stress in the FEM (the roller column): the average over any particle's disc, clipped
// or not, is exactly sigma_yy = -F / A (1e-10 relative).
TEST(FemAccuracy, DiscAveragesOfAUniformField) {
  const Scene s = column_with_rollers();
  const LevelSolution ls = solve_level(s, 2, SolveOptions{});
  for (auto [x, y, r] : {std::tuple{0.5, 1.0, 0.05}, {0.0, 0.0, 0.05}, {1.0, 1.3, 0.02}}) {
    double area = 0;
    const auto a = ls.sampler.disc_average(x, y, r, &area);
    EXPECT_NEAR(a[1], -15e6, 1e-10 * 15e6);
    EXPECT_NEAR(a[0], 0.0, 1e-10 * 15e6);
    EXPECT_GT(area, 0.0);
  }
}

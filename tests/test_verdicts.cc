// The FEM's verdicts (label unit): the convergence analysis on sequences whose behaviour is
// known by construction, the Williams exponent against its eigen-equation, the weak-form
// section resultants on an equilibrated field, the plane-strain closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "cases/analytic.h"
#include "fem_reference/fem.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::fem;

namespace {

// The clamped-free Williams exponent for plane stress, nu = 0.25 (kappa = 2.2), as a number
// found below (Williams.ExponentSolvesTheClampedFreeEquation checks it).
constexpr double kLambda = 0.78107;

// Levels 0..n-1 of a uniform study (h = 2^-k) of `v`, Q2, one clamped-free corner at (0, 0).
ConvergenceInput study_of(const std::vector<double>& v, MetricKind kind, double tol = 1e-4) {
  ConvergenceInput in;
  for (size_t k = 0; k < v.size(); ++k) {
    in.levels.push_back(static_cast<int>(k));
    in.dofs.push_back(100L << (2 * k));
    in.h.push_back(std::pow(0.5, static_cast<double>(k)));
    in.noise.push_back(1e-15);
  }
  in.values = v;
  in.kind = kind;
  in.degree = 2;
  in.tolerance = tol;
  in.corners = {{0.0, 0.0, williams_clamped_free(kolosov_kappa(0.25, false))}};
  return in;
}

}  // namespace

// The admissible orders of convergence.cc, by hand: Q2 with lambda = 0.78107 caps the energy
// rate at m = 0.78107; displacements and resultants 2m - 0.3 = 1.26214 .. 2m + 0.3 = 1.86214
// (the corner's pollution caps every local rate at h^(2 lambda)), disc
// averages m + 1/2 - 0.3 = 0.98107, point stresses min(p, 2m) - 0.3 = 1.26214; without a corner
// (lambda = infinity) Q1 displacements 2 - 0.3 = 1.7 .. 2.3, disc averages 1 + 0.5 - 0.3 = 1.2.
TEST(Verdicts, AdmissibleOrdersByHand) {
  const double l = williams_clamped_free(kolosov_kappa(0.25, false));
  EXPECT_NEAR(admissible_orders(MetricKind::displacement, 2, l)[0], 2 * l - 0.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::displacement, 2, l)[1], 2 * l + 0.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::stress_average, 2, l)[1], 2 * l + 0.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::resultant, 2, l)[0], 2 * l - 0.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::stress_average, 2, l)[0], l + 0.2, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::point_stress, 2, l)[0], 2 * l - 0.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::displacement, 1, INFINITY)[0], 1.7, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::displacement, 1, INFINITY)[1], 2.3, 1e-12);
  EXPECT_NEAR(admissible_orders(MetricKind::stress_average, 1, INFINITY)[0], 1.2, 1e-12);
  EXPECT_EQ(default_metric_kind("field_uy_max_mm"), MetricKind::displacement);
  EXPECT_EQ(default_metric_kind("m_end_knm"), MetricKind::resultant);
  EXPECT_EQ(default_metric_kind("sx_mid_bottom_mpa"), MetricKind::point_stress);
  EXPECT_EQ(default_metric_kind("field_txy_abs_mpa"), MetricKind::stress_extreme);
}

// v_k = 1 + 2^(-1.5k): order 1.5 exactly, inside [1.262, 1.862], so an estimate is given, and
// the bound |d| r / (1 - r) with r = 2^-1.26214 (the smallest admissible order) exceeds the
// true remaining error 2^-6 of the last level (the tail of a geometric series of ratio
// q = 2^-1.5 is |d| q / (1 - q) = 0.547 |d|, the bound 0.716 |d|). With tolerance 1e-1 it is
// converged; with 1e-4, not.
TEST(Verdicts, GeometricConvergenceGetsABoundThatHolds) {
  std::vector<double> v;
  for (int k = 0; k < 5; ++k) v.push_back(1 + std::pow(2.0, -1.5 * k));
  const double d = std::pow(2.0, -6) - std::pow(2.0, -4.5);
  const double r = std::pow(2.0, -(2 * williams_clamped_free(2.2) - 0.3));
  const ConvergedMetric c = analyse_convergence(study_of(v, MetricKind::displacement, 1e-1));
  ASSERT_EQ(c.verdict.status, Status::converged) << c.verdict.reason;
  EXPECT_NEAR(c.order, 1.5, 1e-9);
  EXPECT_NEAR(c.verdict.error_estimate, std::abs(d) * r / (1 - r), 1e-5 * std::abs(d));
  EXPECT_GE(c.verdict.error_estimate, std::pow(2.0, -6));
  EXPECT_NEAR(c.extrapolated, 1.0, 1e-12);  // Richardson with the exact order
  const ConvergedMetric t = analyse_convergence(study_of(v, MetricKind::displacement, 1e-4));
  EXPECT_EQ(t.verdict.status, Status::not_converged);
  EXPECT_FALSE(t.verdict.gateable());
  EXPECT_NE(t.verdict.reason.find("above fem.tolerance"), std::string::npos) << t.verdict.reason;
}

// The issue's fixed beam sigma_x,max levels 5.393, 5.588, 5.481, 5.482 (once "order 9.2,
// +- 7e-7"): the last two changes alternate in sign, so there is no estimate at all.
TEST(Verdicts, AlternatingChangesAreUndeterminedWithoutEstimate) {
  const ConvergedMetric c = analyse_convergence(
      study_of({4.104, 4.925, 5.393, 5.588, 5.481, 5.482}, MetricKind::stress_average));
  EXPECT_EQ(c.verdict.status, Status::undetermined);
  EXPECT_TRUE(std::isnan(c.verdict.error_estimate));
  EXPECT_NE(c.verdict.reason.find("alternate"), std::string::npos) << c.verdict.reason;
}

// One sign, but the change drops by 1000 (order 9.97 > 2m + 0.3 = 1.86): a cancellation, no
// estimate. And order 0.25 (a locked displacement's slow creep) is below 1.262: undetermined,
// never singular; a displacement that grows is never singular either.
TEST(Verdicts, OrdersOutsideTheRangeAreUndeterminedNeverSingular) {
  const ConvergedMetric fast =
      analyse_convergence(study_of({1.0, 1.1, 1.1001}, MetricKind::displacement));
  EXPECT_EQ(fast.verdict.status, Status::undetermined);
  EXPECT_NE(fast.verdict.reason.find("above the admissible"), std::string::npos);
  std::vector<double> slow, grow;
  for (int k = 0; k < 6; ++k) {
    slow.push_back(1 - 0.5 * std::pow(2.0, -0.25 * k));
    grow.push_back(std::pow(2.0, 0.22 * k));
  }
  const ConvergedMetric s = analyse_convergence(study_of(slow, MetricKind::displacement));
  EXPECT_EQ(s.verdict.status, Status::undetermined);
  EXPECT_NE(s.verdict.reason.find("below the admissible"), std::string::npos);
  const ConvergedMetric g = analyse_convergence(study_of(grow, MetricKind::displacement));
  EXPECT_EQ(g.verdict.status, Status::undetermined);
  EXPECT_NE(g.verdict.reason.find("never singular"), std::string::npos) << g.verdict.reason;
}

// Rule 3b (issue 25): v_k = 1 + 2^(-3k), order 3 exactly, above the admissible 1.862: three
// changes of one sign, both orders above p_lo, so the bound of the slowest admissible order,
// |d| r / (1 - r) with r = 2^-1.26214, is given, and it holds: the true remaining error is the
// geometric tail |d| q / (1 - q), q = 2^-3 (0.143 |d| against the bound's 0.716 |d|). The same
// fast last change after a change of the other sign (a cancellation: 1, 0.9, 0.95, 0.9501),
// after a slow one (order 0.5 before it), after an order that jumps, or with only three levels,
// stays undetermined.
TEST(Verdicts, FastMonotoneSequencesAreBoundedAtTheSlowestOrder) {
  std::vector<double> v;
  for (int k = 0; k < 5; ++k) v.push_back(1 + std::pow(2.0, -3.0 * k));
  const double d = std::pow(2.0, -12) - std::pow(2.0, -9);
  const double r = std::pow(2.0, -(2 * williams_clamped_free(2.2) - 0.3));
  const ConvergedMetric c = analyse_convergence(study_of(v, MetricKind::displacement, 1e-1));
  ASSERT_EQ(c.verdict.status, Status::converged) << c.verdict.reason;
  EXPECT_NEAR(c.order, 3.0, 1e-9);
  EXPECT_NEAR(c.verdict.error_estimate, std::abs(d) * r / (1 - r), 1e-6 * std::abs(d));
  EXPECT_GE(c.verdict.error_estimate, std::pow(2.0, -12));  // the true error of the last level
  EXPECT_NE(c.verdict.reason.find("slowest admissible order"), std::string::npos);
  const ConvergedMetric flip =
      analyse_convergence(study_of({1.0, 0.9, 0.95, 0.9501}, MetricKind::stress_average));
  EXPECT_EQ(flip.verdict.status, Status::undetermined);
  EXPECT_TRUE(std::isnan(flip.verdict.error_estimate));
  EXPECT_NE(flip.verdict.reason.find("other sign"), std::string::npos) << flip.verdict.reason;
  const ConvergedMetric slow_first = analyse_convergence(
      study_of({1.0, 1.1, 1.1 + 0.1 * std::sqrt(0.5), 1.1 + 0.1 * std::sqrt(0.5) + 1e-4},
               MetricKind::displacement));
  EXPECT_EQ(slow_first.verdict.status, Status::undetermined);
  EXPECT_NE(slow_first.verdict.reason.find("slower than admissible"), std::string::npos)
      << slow_first.verdict.reason;
  // Orders 2 then 4 (changes 0.1, 0.025, 0.0015625): both above the range, but the order jumps
  // by 2, more than the margin 0.3: the signature of a slow part of the other sign taking over.
  const ConvergedMetric jump =
      analyse_convergence(study_of({1.0, 1.1, 1.125, 1.1265625}, MetricKind::displacement));
  EXPECT_EQ(jump.verdict.status, Status::undetermined);
  EXPECT_NE(jump.verdict.reason.find("order jumps"), std::string::npos) << jump.verdict.reason;
  const ConvergedMetric three =
      analyse_convergence(study_of({v[0], v[1], v[2]}, MetricKind::displacement));
  EXPECT_EQ(three.verdict.status, Status::undetermined);
  EXPECT_NE(three.verdict.reason.find("four levels needed"), std::string::npos);
}

// v_k = 3 + 2 h_k^(lambda - 1), h_k = 2^-k, sitting at the corner: the changes grow by
// 2^(1 - lambda) per level, so the observed exponent is lambda - 1 exactly. Four levels:
// singular, with the exponents and the location. Three levels: undetermined (too few). The same
// growth away from the corner, at a crack's rate (-0.5), or called a displacement: undetermined.
TEST(Verdicts, CornerGrowthAtTheWilliamsRateIsSingular) {
  std::vector<double> v, crack;
  for (int k = 0; k < 5; ++k) {
    v.push_back(3 + 2 * std::pow(2.0, -k * (kLambda - 1)));
    crack.push_back(3 + 2 * std::pow(2.0, 0.5 * k));
  }
  ConvergenceInput in = study_of(v, MetricKind::stress_extreme);
  in.where.assign(v.size(), Location{0.0, 0.0, -1});
  const ConvergedMetric c = analyse_convergence(in);
  ASSERT_EQ(c.verdict.status, Status::singular) << c.verdict.reason;
  EXPECT_NEAR(c.verdict.observed_exponent, kLambda - 1, 1e-4);
  EXPECT_NEAR(c.verdict.expected_exponent, kLambda - 1, 1e-4);
  EXPECT_EQ(c.verdict.location.x, 0.0);
  EXPECT_TRUE(std::isnan(c.verdict.error_estimate));

  ConvergenceInput three = in;
  for (auto* vec : {&three.values, &three.h, &three.noise}) vec->resize(3);
  three.levels.resize(3);
  three.dofs.resize(3);
  three.where.resize(3);
  const ConvergedMetric t = analyse_convergence(three);
  EXPECT_EQ(t.verdict.status, Status::undetermined);
  EXPECT_NE(t.verdict.reason.find("too few"), std::string::npos) << t.verdict.reason;

  ConvergenceInput far = in;
  far.where.assign(v.size(), Location{3.0, 0.5, -1});
  EXPECT_EQ(analyse_convergence(far).verdict.status, Status::undetermined);
  ConvergenceInput fast = study_of(crack, MetricKind::stress_extreme);
  fast.where.assign(crack.size(), Location{0.0, 0.0, -1});
  EXPECT_EQ(analyse_convergence(fast).verdict.status, Status::undetermined);
  ConvergenceInput disp = in;
  disp.kind = MetricKind::displacement;
  EXPECT_EQ(analyse_convergence(disp).verdict.status, Status::undetermined);
}

// Changes at the level of the solves' round-off (cond(K) eps): converged, with the round-off as
// the estimate (not "exact": a discretisation error may hide below that floor; an L/h = 100
// beam's is 2e-5 relative). Round-off above the tolerance: not converged. One or two levels: undetermined.
TEST(Verdicts, RoundOffTwoLevelsAndTheTolerance) {
  ConvergenceInput in = study_of({2.0, 2.0 + 1e-14, 2.0 - 1e-14}, MetricKind::resultant);
  in.noise.assign(3, 1e-12);
  const ConvergedMetric e = analyse_convergence(in);
  ASSERT_EQ(e.verdict.status, Status::converged) << e.verdict.reason;
  EXPECT_NEAR(e.verdict.error_estimate, 2e-12, 1e-20);
  in.noise.assign(3, 1e-2);
  in.values = {2.0, 2.001, 2.0005};
  EXPECT_EQ(analyse_convergence(in).verdict.status, Status::not_converged);
  EXPECT_EQ(analyse_convergence(study_of({1.0, 1.1}, MetricKind::displacement)).verdict.status,
            Status::undetermined);
  EXPECT_EQ(analyse_convergence(study_of({1.0}, MetricKind::displacement)).verdict.status,
            Status::undetermined);
}

// The clamped-free eigen-equation of corners.cc, written out here for alpha = pi / 2:
//   kappa^2 + 1 + 2 kappa cos(pi lambda) = 4 lambda^2.
// The computed exponent is a root (1e-12) and the smallest one (f > 0 below it). Two exact
// cases: kappa = 3 (nu = 0, plane strain) gives (kappa - 1)^2 = 4 at lambda = 1; lambda = 2/3
// (cos = -1/2) needs kappa^2 - kappa + 1 - 16/9 = 0, kappa = (1 + sqrt(37) / 3) / 2.
TEST(Williams, ExponentSolvesTheClampedFreeEquation) {
  auto f = [](double l, double k) { return k * k + 1 + 2 * k * std::cos(M_PI * l) - 4 * l * l; };
  for (double kappa : {kolosov_kappa(0.25, false), kolosov_kappa(0.25, true),
                       kolosov_kappa(0.3, true), kolosov_kappa(0.499, true)}) {
    const double l = williams_clamped_free(kappa);
    EXPECT_NEAR(f(l, kappa), 0.0, 1e-12) << kappa;
    EXPECT_NEAR(clamped_free_equation(l, kappa, M_PI / 2), 0.0, 1e-12);
    for (double x = 0.01; x < l - 1e-6; x += 0.01) EXPECT_GT(f(x, kappa), 0.0) << x;
  }
  EXPECT_NEAR(kolosov_kappa(0.25, false), 2.2, 1e-15);
  EXPECT_NEAR(kolosov_kappa(0.25, true), 2.0, 1e-15);
  EXPECT_NEAR(williams_clamped_free(2.2), kLambda, 1e-5);
  EXPECT_NEAR(williams_clamped_free(3.0), 1.0, 1e-9);
  EXPECT_NEAR(williams_clamped_free((1 + std::sqrt(37.0) / 3) / 2), 2.0 / 3.0, 1e-12);
}

// The same boundary conditions set up independently: phi = A z^l, psi = B z^l (A, B complex),
// stresses from sigma_xx + sigma_yy = 4 Re phi', sigma_yy - sigma_xx + 2 i sigma_xy =
// 2 (conj(z) phi'' + psi'), displacement 2 mu u = kappa phi - z conj(phi') - conj(psi); u = 0
// on theta = 0, sigma n = 0 on theta = pi / 2. The 4 x 4 real determinant in (A, B) changes
// sign exactly at the exponent (bracket 1e-6) and nowhere else in (0.05, 1).
TEST(Williams, IndependentDeterminantVanishesAtTheExponent) {
  using C = std::complex<double>;
  const double kappa = 2.2, a = M_PI / 2;
  auto det = [&](double l) {
    double M[4][4];
    const C basis[4][2] = {{1, 0}, {C(0, 1), 0}, {0, 1}, {0, C(0, 1)}};
    for (int c = 0; c < 4; ++c) {
      const C A = basis[c][0], B = basis[c][1];
      const C U = kappa * A - std::conj(A * l) - std::conj(B);  // at z = 1
      const C z = std::polar(1.0, a);
      const C dphi = A * l * std::pow(z, l - 1), ddphi = A * l * (l - 1) * std::pow(z, l - 2);
      const C dpsi = B * l * std::pow(z, l - 1);
      const double s1 = 4 * dphi.real();
      const C s2 = 2.0 * (std::conj(z) * ddphi + dpsi);
      const double syy = 0.5 * (s1 + s2.real()), sxx = 0.5 * (s1 - s2.real()),
                   sxy = 0.5 * s2.imag();
      const double nx = -std::sin(a), ny = std::cos(a);
      const double col[4] = {U.real(), U.imag(), sxx * nx + sxy * ny, sxy * nx + syy * ny};
      for (int r = 0; r < 4; ++r) M[r][c] = col[r];
    }
    double d = 1;  // Gaussian elimination with partial pivoting
    for (int i = 0; i < 4; ++i) {
      int p = i;
      for (int r = i + 1; r < 4; ++r)
        if (std::abs(M[r][i]) > std::abs(M[p][i])) p = r;
      if (p != i) {
        for (int c = 0; c < 4; ++c) std::swap(M[i][c], M[p][c]);
        d = -d;
      }
      d *= M[i][i];
      for (int r = i + 1; r < 4; ++r) {
        const double f = M[r][i] / M[i][i];
        for (int c = i; c < 4; ++c) M[r][c] -= f * M[i][c];
      }
    }
    return d;
  };
  const double l = williams_clamped_free(kappa);
  EXPECT_LT(det(l - 1e-6) * det(l + 1e-6), 0.0);
  int changes = 0;
  for (double x = 0.05; x < 1.0; x += 0.001) changes += det(x) * det(x + 0.001) < 0;
  EXPECT_EQ(changes, 1);
}

// Clamped-free corners are where a fixed (or pinned) edge meets a free one: the fixed beam has
// four, the cantilever two (left edge), the column two (bottom); rollers make none.
TEST(Williams, SingularCornersOfSupports) {
  const Scene fb = test::fixed_beam_scene();
  EXPECT_EQ(singular_corners(fb, false).size(), 4u);
  Scene cant = fb;
  cant.supports[static_cast<int>(Edge::right)] = SupportKind::none;
  const auto c = singular_corners(cant, false);
  ASSERT_EQ(c.size(), 2u);
  for (const Corner& k : c) {
    EXPECT_EQ(k.x, 0.0);
    EXPECT_NEAR(k.lambda, kLambda, 1e-5);
  }
  Scene rollers = fb;
  rollers.supports = {SupportKind::roller_y, SupportKind::none, SupportKind::roller_x,
                      SupportKind::none};
  EXPECT_TRUE(singular_corners(rollers, false).empty());
  EXPECT_NEAR(singular_corners(fb, true)[0].lambda, williams_clamped_free(2.0), 1e-12);
}

// An orthotropic material.stiffness: the clamped-free corners are still listed (where the
// Williams exponent would be), with lambda unknown (NaN), since corners.cc derives the isotropic
// exponent only.
TEST(Williams, OrthotropicStiffnessMakesTheExponentUnknown) {
  Scene fb = test::fixed_beam_scene();
  fb.material.stiffness = std::array<double, 4>{30e9, 0.0, 30e9, 12e9};
  const auto c = singular_corners(fb, false);
  ASSERT_EQ(c.size(), 4u);
  for (const Corner& k : c) EXPECT_TRUE(std::isnan(k.lambda));
}

// Rule 5 of convergence.cc: with an unknown corner exponent no stress is bounded by a rate and
// none is singular, while a displacement converging at the degree's rate (Q2: 2p = 4, changes
// shrinking 16-fold per level, in [3.7, 4.3]) is bounded as without a corner:
// |d2| r / (1 - r), r = 2^-3.7.
TEST(Verdicts, UnknownCornerExponentBoundsNoStress) {
  std::vector<double> conv, grow;
  for (int k = 0; k < 6; ++k) {
    conv.push_back(1.0 + 0.01 * std::pow(16.0, -k));
    grow.push_back(1.0 + 0.01 * std::pow(2.0, 0.22 * k));  // as the isotropic corner's extreme
  }
  const Corner unknown{0.0, 0.0, NAN};
  for (MetricKind k : {MetricKind::point_stress, MetricKind::stress_average,
                       MetricKind::stress_extreme}) {
    ConvergenceInput in = study_of(conv, k);
    in.corners = {unknown};
    const ConvergedMetric m = analyse_convergence(in);
    EXPECT_EQ(m.verdict.status, Status::undetermined) << kind_name(k);
    EXPECT_NE(m.verdict.reason.find("corner exponent is unknown"), std::string::npos);
  }
  ConvergenceInput g = study_of(grow, MetricKind::stress_extreme);
  for (size_t i = 0; i < g.values.size(); ++i) g.where.push_back(Location{0.0, 0.0});
  g.corners = {unknown};
  EXPECT_EQ(analyse_convergence(g).verdict.status, Status::undetermined);
  ConvergenceInput d = study_of(conv, MetricKind::displacement);
  d.corners = {unknown};
  const ConvergedMetric m = analyse_convergence(d);
  EXPECT_EQ(m.verdict.status, Status::converged);
  const double d2 = conv[5] - conv[4], r = std::pow(2.0, -3.7);
  EXPECT_NEAR(m.bound, std::abs(d2) * r / (1 - r), 1e-12 * std::abs(d2));
  EXPECT_NE(m.verdict.reason.find("corner exponent unknown"), std::string::npos);
}

namespace {

// Q2 cells of size 1 on [0, 3] x [0, 2] holding a field in equilibrium with a load q (down) on
// the top edge and a free bottom edge (y' = y - 1 in [-1, 1], c = 1, thickness b):
//   sigma_yy = -q/2 - 3 q y'/4 + q y'^3/4   (-q on top, 0 below, d/dy' = 0 on both),
//   tau_xy   = 3 q x (1 - y'^2) / 4        (from d tau/dx + d sigma_yy/dy = 0, zero on both),
//   sigma_xx = 3 q x^2 y' / 4              (from d sigma_xx/dx + d tau/dy = 0).
// sigma_xx and tau_xy are in Q2 (sigma_yy is not, and is not used by the resultants).
// The force of the right part on the left part at x: V = b int tau dy' = q x b, N = 0,
// M = -b int sigma_xx y' dy' = -q x^2 b / 2.
CellField equilibrated_beam(double q) {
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
            const double x = i + g[a], y = j + g[b] - 1.0;
            const double v[kComponents] = {0.0, 0.0, 0.75 * q * x * x * y, 0.0,
                                           0.75 * q * x * (1 - y * y)};
            f.values.push_back(v[comp]);
          }
    }
  return f;
}

}  // namespace

// The weak-form resultants equal the direct ones (and the closed form) for a field in
// equilibrium with the loads given, at cuts inside a cell, on a cell edge and at x = 0.
// Tolerance 1e-10 relative: Gauss quadrature is exact for these polynomials.
TEST(Sections, BalancedResultantsOfAnEquilibratedField) {
  const double q = 2.0e5, b = 0.5;
  const Sampler s(equilibrated_beam(q), b);
  for (double x : {0.0, 0.37, 1.0, 1.5, 2.0, 2.8}) {
    // The line load of the top traction -q over the thickness b is -q b [N/m].
    const auto w = s.section_balanced(x, {0.0, -q * b}, {0.0, 0.0});
    const auto d = s.section_at_x(x);
    const double scale = q * 9 * b;
    EXPECT_NEAR(w.V, q * x * b, 1e-10 * scale) << x;
    EXPECT_NEAR(w.M, -q * x * x * b / 2, 1e-10 * scale) << x;
    EXPECT_NEAR(w.N, 0.0, 1e-10 * scale) << x;
    if (x > 0) {
      EXPECT_NEAR(d.V, w.V, 1e-10 * scale) << x;
      EXPECT_NEAR(d.M, w.M, 1e-10 * scale) << x;
    }
  }
}

// Extremes carry where they sit: sigma_xx = 2 + 3 x - y of test_fem.cc's synthetic field on
// [0, 3] x [0, 2] is largest at (3, 0) and smallest at (0, 2), cell vertices.
TEST(Sections, ExtremesCarryTheirLocation) {
  CellField f = equilibrated_beam(1.0);
  for (size_t c = 0; c < f.box.size(); ++c)
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) {
        const double x = f.box[c][0] + f.nodes[a], y = f.box[c][2] + f.nodes[b];
        f.values[(c * kComponents + kSxx) * 9 + a + 3 * b] = 2 + 3 * x - y;
      }
  const Sampler s(f, 1.0);
  const auto e = s.extremes();
  EXPECT_NEAR(e.sx_max, 11.0, 1e-12);
  EXPECT_NEAR(e.at_sx_max.x, 3.0, 1e-12);
  EXPECT_NEAR(e.at_sx_max.y, 0.0, 1e-12);
  EXPECT_NEAR(e.at_sx_min.x, 0.0, 1e-12);
  EXPECT_NEAR(e.at_sx_min.y, 2.0, 1e-12);
  EXPECT_NEAR(s.cell_size_at(1.5, 0.5), 1.0, 1e-12);
}

// Plane strain closed forms by hand (E = 30 GPa, nu = 0.25: E' = E / (1 - nu^2) = 32 GPa,
// G = 12 GPa either way, kappa = 5/6).
//   fixed beam, q = 250 kN/m, L = 6, I = 1/12: q L^4 / (384 E' I) = 3.24e8 / 1.024e12
//     = 0.31640625 mm (plane stress 0.3375 mm), shear q L^2 / (8 kappa G A) = 0.1125 mm.
//   cantilever, P = 100 kN, L = 4, I = 0.5^4 / 12: P L^3 / (3 E' I) = 12.8 mm (plane stress
//     13.65333 mm), shear P L / (kappa G A) = 0.16 mm.
//   column, F = 15 MN, l = 2, A = 1: F l / (E' A) = 0.9375 mm; the calibration's d_a of eq. 11
//     stays F l / (E A) = 1 mm (the DEM knows no plane).
TEST(Analytic, PlaneStrainClosedForms) {
  Scene fb = test::fixed_beam_scene();
  EXPECT_NEAR(analytic_metrics(fb).at("uy_mid_mm"), -(0.3375 + 0.1125), 1e-12);
  fb.fem.plane_strain = true;
  EXPECT_NEAR(analytic_metrics(fb).at("uy_mid_eb_mm"), -0.31640625, 1e-12);
  EXPECT_NEAR(analytic_metrics(fb).at("uy_mid_mm"), -(0.31640625 + 0.1125), 1e-12);
  EXPECT_NE(analytic_assumptions(fb).find("plane strain"), std::string::npos);
  EXPECT_NE(analytic_assumptions(fb).find("kappa = 5/6"), std::string::npos);

  Scene c = load_scene(BBM_SOURCE_DIR "/cases/cantilever.toml");
  EXPECT_NEAR(analytic_metrics(c).at("uy_tip_mm"), -(6.4e6 / 4.6875e8 * 1e3 + 0.16), 1e-9);
  c.fem.plane_strain = true;
  EXPECT_NEAR(analytic_metrics(c).at("uy_tip_mm"), -(12.8 + 0.16), 1e-9);

  Scene col = load_scene(BBM_SOURCE_DIR "/cases/axial_mesh1.toml");
  col.fem.plane_strain = true;
  EXPECT_NEAR(analytic_metrics(col).at("uy_top_mean_mm"), -0.9375, 1e-12);
  EXPECT_NEAR(axial_reference_displacement(col), 1e-3, 1e-15);
  EXPECT_NE(analytic_assumptions(col).find("E' = E / (1 - nu^2)"), std::string::npos);
}

// The beam bond of eq. (6): invariants of the element matrix and closed forms of chains.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dem/beam.h"
#include "dem/model.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

// Rigid-body modes of a bond from (x1,y1) to (x2,y2) in global DOFs: two translations and a
// rotation theta about the origin (u = -theta y, v = theta x, every rotation DOF = theta).
Eigen::Matrix<double, 6, 3> rigid_modes(double x1, double y1, double x2, double y2) {
  Eigen::Matrix<double, 6, 3> R;
  R << 1, 0, -y1,  //
      0, 1, x1,    //
      0, 0, 1,     //
      1, 0, -y2,   //
      0, 1, x2,    //
      0, 0, 1;
  return R;
}

}  // namespace

// Symmetric, positive semi-definite with exactly three zero eigenvalues (the rigid modes),
// and K r = 0 for every rigid mode at arbitrary orientations. Tolerance 1e-12 relative to
// the largest entry: the entries are exact rational expressions, only rounding remains.
TEST(Beam, SymmetricPsdAndRigidModesAtAnyAngle) {
  const double E = 30e9, b = 1.0;
  const BeamSection sec = beam_section(0.05, 0.02, 0.715, b);
  for (double phi : {0.0, 0.3, 1.1, M_PI / 2, 2.5, -2.0, 4.0}) {
    const double l = 0.0707, x1 = 0.37, y1 = -1.2;
    const double x2 = x1 + l * std::cos(phi), y2 = y1 + l * std::sin(phi);
    const Mat6 K = beam_stiffness_global(E, sec, x1, y1, x2, y2);
    const double scale = K.cwiseAbs().maxCoeff();
    EXPECT_LT((K - K.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    const Eigen::Matrix<double, 6, 3> R = rigid_modes(x1, y1, x2, y2);
    const double force = (K * R).cwiseAbs().maxCoeff();
    EXPECT_LT(force, 1e-12 * scale * std::max(1.0, std::abs(x1) + std::abs(y1) + 1.0))
        << "phi = " << phi;
    Eigen::SelfAdjointEigenSolver<Mat6> es(0.5 * (K + K.transpose()));
    const auto ev = es.eigenvalues();
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(ev[k]), 1e-10 * ev[5]);
    for (int k = 3; k < 6; ++k) EXPECT_GT(ev[k], 1e-8 * ev[5]);
  }
}

// The printed eq. (6) fails the rigid-rotation test: with v2 = l theta and th1 = th2 = theta
// (a rigid rotation, in its clockwise convention th = -theta) it gives end moments of
// magnitude 4 E I theta / l. Derived by hand from the printed rows 3 and 6.
TEST(Beam, PrintedEq6GivesMomentsForRigidRotation) {
  const double E = 30e9, A = 0.07, I = 2.9e-5, l = 0.1, theta = 1e-3;
  const Mat6 K = beam_stiffness_printed_eq6(E, A, I, l);
  Vec6 u;
  u << 0, 0, -theta, 0, l * theta, -theta;  // clockwise-positive rotations
  const Vec6 f = K * u;
  EXPECT_NEAR(std::abs(f[2]), 4 * E * I * theta / l, 1e-9 * E * I * theta / l);
  EXPECT_NEAR(std::abs(f[5]), 4 * E * I * theta / l, 1e-9 * E * I * theta / l);
  // The corrected matrix gives zero for the same motion (counter-clockwise rotations).
  Vec6 v;
  v << 0, 0, theta, 0, l * theta, theta;
  EXPECT_LT((beam_stiffness_local(E, A, I, l) * v).cwiseAbs().maxCoeff(), 1e-9);
}

using test::chain;  // tests/test_util.h

// Cantilever of n bonds, tip force P across it: Euler-Bernoulli is exact for cubic Hermite
// elements under end loads, so tip deflection P L^3 / (3 E I) and rotation P L^2 / (2 E I)
// hold to rounding (1e-10 relative), at any orientation of the chain.
TEST(Beam, CantileverChainTipDeflectionAndRotation) {
  const int n = 12;
  const double spacing = 0.1, lambda = 0.7, P = 2.5e4;
  for (double phi : {0.0, 0.4, -1.3}) {
    const Vec2 f{-P * std::sin(phi), P * std::cos(phi)};  // perpendicular to the chain
    const Model m = chain(n, phi, spacing, lambda, f);
    const Eigen::VectorXd u = solve_static(m);
    const double L = n * spacing, E = m.young, I = m.bonds.I[0];
    const double w = -u[3 * n] * std::sin(phi) + u[3 * n + 1] * std::cos(phi);
    EXPECT_NEAR(w, P * L * L * L / (3 * E * I), 1e-10 * P * L * L * L / (3 * E * I));
    EXPECT_NEAR(u[3 * n + 2], P * L * L / (2 * E * I), 1e-10 * P * L * L / (2 * E * I));
  }
}

// Axial chain: F L / (E A) at the tip, and N = F in every bond (eq. 7 gives sigma = F / A).
TEST(Beam, AxialChainElongationAndBondStress) {
  const int n = 9;
  const double spacing = 0.1, lambda = 0.85, F = 1e6, phi = 0.7;
  const Model m = chain(n, phi, spacing, lambda, {F * std::cos(phi), F * std::sin(phi)});
  const Eigen::VectorXd u = solve_static(m);
  const double L = n * spacing, EA = m.young * m.bonds.A[0];
  const double d = u[3 * n] * std::cos(phi) + u[3 * n + 1] * std::sin(phi);
  EXPECT_NEAR(d, F * L / EA, 1e-10 * F * L / EA);
  const Result r = post_process(m, u);
  for (int b = 0; b < n; ++b) {
    EXPECT_NEAR(r.bonds.N[b], F, 1e-9 * F);
    EXPECT_NEAR(r.bonds.sigma_max[b], F / m.bonds.A[b], 1e-6 * F / m.bonds.A[b]);
    EXPECT_NEAR(r.bonds.tau[b], 0.0, 1e-9 * F / m.bonds.A[b]);
  }
}

// Eqs. (7)(8) on the cantilever: the root bond carries V = P and the largest moment
// M = P L, so sigma = +- P L h / (2 I) and tau = 3 P / (2 A).
TEST(Beam, CantileverRootBondStresses) {
  const int n = 10;
  const double P = 1e4;
  const Model m = chain(n, 0.0, 0.1, 0.7, {0.0, P});
  const Result r = post_process(m, solve_static(m));
  const double L = n * 0.1, h = m.bonds.h[0], I = m.bonds.I[0], A = m.bonds.A[0];
  EXPECT_NEAR(r.bonds.sigma_max[0], P * L * h / (2 * I), 1e-8 * P * L * h / (2 * I));
  EXPECT_NEAR(r.bonds.sigma_min[0], -P * L * h / (2 * I), 1e-8 * P * L * h / (2 * I));
  EXPECT_NEAR(r.bonds.tau[0], 1.5 * P / A, 1e-8 * P / A);
  EXPECT_NEAR(std::abs(r.bonds.V[0]), P, 1e-8 * P);
}

// Slender chains solve (issue 10: the static solve refused L/h >= 60 on a relative residual of
// 1.2e-8 while its backward error was 1e-16). n bonds of h = 2 lambda r = spacing (lambda = 1)
// make L/h = n; Euler-Bernoulli is exact for Hermite elements under an end load, so the tip
// deflection is P L^3 / (3 E I) up to the round-off of an ill-conditioned K: a backward-stable
// solve leaves a forward error of at most about cond_2(K) eps, with cond_2 from the singular
// values of the free part of K (dense, 3n DOFs). Tolerance 10 cond_2(K) eps relative.
TEST(Beam, SlenderChainsSolveToEulerBernoulli) {
  for (int n : {60, 100, 200}) {
    const double spacing = 0.1, P = 1e3;
    const Model m = chain(n, 0.0, spacing, 1.0, {0.0, P});
    const Eigen::VectorXd u = solve_static(m);
    const double L = n * spacing, w = P * L * L * L / (3 * m.young * m.bonds.I[0]);
    const Eigen::MatrixXd K = Eigen::MatrixXd(assemble_stiffness(m)).bottomRightCorner(3 * n, 3 * n);
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(K).singularValues();
    const double cond = sv.maxCoeff() / sv.minCoeff();
    EXPECT_NEAR(u[3 * n + 1], w, 10 * cond * 2.2e-16 * w) << "n = " << n << ", cond " << cond;
  }
}

// The assembled DEM model: loads, supports, mechanisms, the static solve against closed forms,
// and the particle stress of eq. (10).
#include <gtest/gtest.h>

#include <cmath>

#include "cases/analytic.h"
#include "dem/model.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

Scene column(Packing packing, double spacing = 0.1) {
  Scene s;
  s.file = "column";
  s.geometry = {1.0, 2.0, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::fixed;
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, -15e6}, true};  // 15 MN over 1 m
  s.dem.packing = packing;
  s.dem.spacing = spacing;
  s.dem.lambdas = {1.0};
  s.analytic = AnalyticKind::axial;
  return s;
}

}  // namespace

// Tributary lengths add up to the edge: the nodal loads sum to q L, and for the square grid
// the corner particles carry half of an interior one.
TEST(Model, EdgeLoadSumsToLineLoadTimesLength) {
  const Model m = build_model(column(Packing::square), 1.0);
  double fy = 0;
  for (int k = 0; k < m.particles.size(); ++k) fy += m.f_ext[3 * k + 1];
  EXPECT_NEAR(fy, -15e6, 1e-6);
  const auto& top = m.particles.on(Edge::top);
  EXPECT_NEAR(m.f_ext[3 * top.front() + 1], 0.5 * m.f_ext[3 * top[1] + 1], 1e-6);
}

// Mesh 1 column by hand: 11 independent chains of 20 bonds, k = E b (2 lambda r) / (2 r) per
// bond. By reciprocity the mean top displacement is F / (11 k_chain) whatever the load split,
// so d / d_a = (10 / 11) / lambda exactly (PAPER_NOTES). Tolerance 1e-10: only rounding.
TEST(Model, SquareColumnMatchesTheClosedForm) {
  const Scene s = column(Packing::square);
  const double da = axial_reference_displacement(s);
  for (double lam : {1.0, 0.85, 0.7, 0.5}) {
    const Result r = run_static(s, lam);
    const double d = std::abs(r.metrics.at("uy_top_mean_mm")) * 1e-3;
    EXPECT_NEAR(d / da, (10.0 / 11.0) / lam, 1e-10 / lam) << "lambda " << lam;
  }
}

// Eq. (10) for an interior particle of the mesh 1 column loaded by F / 11 on each top particle:
// every chain is then uniformly compressed by N = F / 11 and the horizontal bonds stay idle;
// contact points at +-r give sigma_yy = -2 N r / (pi r^2 b), sigma_xx = sigma_xy = 0.
TEST(Model, ParticleStressOfTheSquareColumn) {
  const Scene s = column(Packing::square);
  Model m = build_model(s, 1.0);
  m.f_ext.setZero();
  for (int k : m.particles.on(Edge::top)) m.f_ext[3 * k + 1] = -15e6 / 11;
  const Result r = post_process(m, solve_static(m));
  const int k = 5 + 11 * 10;  // x = 0.5, y = 1.0
  ASSERT_NEAR(m.particles.x[k], 0.5, 1e-12);
  ASSERT_NEAR(m.particles.y[k], 1.0, 1e-12);
  const double N = 15e6 / 11, rad = 0.05;
  const double expected = -2.0 * N * rad / (M_PI * rad * rad * 1.0);
  EXPECT_NEAR(r.stress.yy[k], expected, 1e-8 * std::abs(expected));
  EXPECT_NEAR(r.stress.xx[k], 0.0, 1e-8 * std::abs(expected));
  EXPECT_NEAR(r.stress.txy(k), 0.0, 1e-8 * std::abs(expected));
}

// A rigid-body motion of the whole packing gives no bond force and no particle stress.
TEST(Model, RigidMotionGivesNoForceOrStress) {
  const Model m = build_model(column(Packing::square_centered), 0.7);
  Eigen::VectorXd u(m.dofs());
  const double tx = 1e-3, ty = -2e-3, th = 3e-4;
  for (int k = 0; k < m.particles.size(); ++k) {
    u[3 * k] = tx - th * m.particles.y[k];
    u[3 * k + 1] = ty + th * m.particles.x[k];
    u[3 * k + 2] = th;
  }
  Eigen::VectorXd f;
  internal_forces(m, u, f);
  const double scale = m.young * m.bonds.A[0] / m.bonds.l[0] * 1e-3;  // k * |u|
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-9 * scale);
  const Result r = post_process(m, u);
  for (int b = 0; b < r.bond_count; ++b) EXPECT_LT(std::abs(r.bonds.N[b]), 1e-9 * scale);
}

// internal_forces (bond by bond) equals the assembled K u.
TEST(Model, MatrixFreeForcesEqualAssembledStiffness) {
  const Model m = build_model(column(Packing::hexagonal), 0.7);
  Eigen::VectorXd u = Eigen::VectorXd::Random(m.dofs()) * 1e-4;
  Eigen::VectorXd f;
  internal_forces(m, u, f);
  const Eigen::VectorXd g = assemble_stiffness(m) * u;
  EXPECT_LT((f - g).norm(), 1e-12 * g.norm());
}

// The static solution is in equilibrium: K u = f on every free DOF.
TEST(Model, StaticSolutionIsInEquilibrium) {
  const Model m = build_model(column(Packing::square_centered), 0.715);
  const Eigen::VectorXd u = solve_static(m);
  Eigen::VectorXd f;
  internal_forces(m, u, f);
  double worst = 0;
  for (int d = 0; d < m.dofs(); ++d)
    if (!m.held[d]) worst = std::max(worst, std::abs(f[d] - m.f_ext[d]));
  EXPECT_LT(worst, 1e-8 * m.f_ext.cwiseAbs().maxCoeff());
}

TEST(Model, UnbondedParticleIsAMechanism) {
  Scene s = column(Packing::square);
  Particles p = make_packing(Packing::square, s.geometry, 0.1);
  p.add(0.55, 1.05, 0.01);  // a small disc in a cell, touching nothing
  tag_edges(p);
  const BondList b = detect_bonds(p, 0.02);
  try {
    build_model(std::move(p), b, s, 1.0);
    FAIL() << "expected MechanismError";
  } catch (const MechanismError& e) {
    EXPECT_NE(std::string(e.what()).find("unbonded particle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0.55"), std::string::npos) << e.what();
  }
}

TEST(Model, ClusterWithoutSupportIsAMechanism) {
  Scene s = column(Packing::square);
  Particles p = make_packing(Packing::square, s.geometry, 0.1);
  p.add(5.0, 5.0, 0.05);  // a separate pair far away, bonded to each other only
  p.add(5.1, 5.0, 0.05);
  tag_edges(p);
  // The outlier moves the packing's top and right extremes; restore the column's edges.
  p.edge = make_packing(Packing::square, s.geometry, 0.1).edge;
  const BondList b = detect_bonds(p, 0.02);
  try {
    build_model(std::move(p), b, s, 1.0);
    FAIL() << "expected MechanismError";
  } catch (const MechanismError& e) {
    EXPECT_NE(std::string(e.what()).find("has no support"), std::string::npos) << e.what();
  }
}

TEST(Model, RollerOnlyLeavesTranslationFree) {
  Scene s = column(Packing::square);
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::roller_x;  // u_y held only
  try {
    build_model(s, 1.0);
    FAIL() << "expected MechanismError";
  } catch (const MechanismError& e) {
    EXPECT_NE(std::string(e.what()).find("translation in x"), std::string::npos) << e.what();
  }
  // A roller on the bottom and one on the left hold all three rigid modes.
  s.supports[static_cast<int>(Edge::left)] = SupportKind::roller_y;
  EXPECT_NO_THROW(build_model(s, 1.0));
}

// A single pinned particle would let the body spin about it.
TEST(Model, OnePinLeavesRotationFree) {
  Scene s = column(Packing::square);
  Particles p = make_packing(Packing::square, s.geometry, 0.1);
  const BondList b = detect_bonds(p, 0.02);
  p.edge[static_cast<int>(Edge::bottom)] = {0};
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::pinned;
  try {
    build_model(std::move(p), b, s, 1.0);
    FAIL() << "expected MechanismError";
  } catch (const MechanismError& e) {
    EXPECT_NE(std::string(e.what()).find("rotation"), std::string::npos) << e.what();
  }
}

// Symmetry: the fixed beam is symmetric about x = L/2, so mirror particles have equal u_y and
// opposite u_x (to solver rounding, 1e-9 relative).
TEST(Model, FixedBeamIsSymmetric) {
  const Scene s = test::fixed_beam_scene(0.1);
  const Model m = build_model(s, 0.715);
  const Eigen::VectorXd u = solve_static(m);
  const Particles& p = m.particles;
  const double scale = u.cwiseAbs().maxCoeff();
  int checked = 0;
  for (int a = 0; a < p.size(); ++a)
    for (int b = 0; b < p.size(); ++b)
      if (std::abs(p.x[b] - (6.0 - p.x[a])) < 1e-9 && std::abs(p.y[b] - p.y[a]) < 1e-9 &&
          std::abs(p.r[a] - p.r[b]) < 1e-12 && a < b && (a % 37 == 0)) {
        EXPECT_NEAR(u[3 * a + 1], u[3 * b + 1], 1e-9 * scale);
        EXPECT_NEAR(u[3 * a], -u[3 * b], 1e-9 * scale);
        ++checked;
      }
  EXPECT_GT(checked, 10);
}

// The breakage flag of eqs. (7)(8): in the mesh 1 column under F / 11 per chain every vertical
// bond carries N = -F/11, so sigma_min = -F / (11 A) with A = b 2 lambda r; a compressive
// strength just below |sigma_min| flags every vertical bond (21 * 11 - 11 = 220 of them), just
// above flags none.
TEST(Model, BreakageFlagAgainstAllowableStress) {
  Scene s = column(Packing::square);
  const double A = 1.0 * 2 * 1.0 * 0.05, sigma = 15e6 / 11 / A;
  for (double factor : {0.999, 1.001}) {
    s.material.compressive_strength = factor * sigma;
    Model m = build_model(s, 1.0);
    m.f_ext.setZero();
    for (int k : m.particles.on(Edge::top)) m.f_ext[3 * k + 1] = -15e6 / 11;
    const Result r = post_process(m, solve_static(m));
    int broken = 0;
    for (uint8_t b : r.bonds.broken) broken += b;
    EXPECT_EQ(broken, factor < 1 ? 220 : 0) << factor;
    EXPECT_EQ(r.metrics.at("bonds_broken"), broken);
  }
}

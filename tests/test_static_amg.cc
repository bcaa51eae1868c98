// dem.static_solver = "amg" (dem/static_amg.h): PCG with Trilinos ML's smoothed aggregation
// against the direct solve (CHOLMOD LL^T with one refinement step) on the same model,
// each answer within the error bar the iterative solve states for itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cases/scene.h"
#include "dem/model.h"
#include "dem/run.h"
#include "dem/static_amg.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

// max |e_d| / max |x_d| over the translations (rotations = false) or the rotations.
double rel_by_kind(const Eigen::VectorXd& e, const Eigen::VectorXd& x, bool rotations) {
  double en = 0, xn = 0;
  for (Eigen::Index d = 0; d < x.size(); ++d)
    if ((d % 3 == 2) == rotations) {
      en = std::max(en, std::abs(e[d]));
      xn = std::max(xn, std::abs(x[d]));
    }
  return en / xn;
}

struct Pair {
  Eigen::VectorXd direct, amg;
  StaticSolveInfo di, ai;
  Model m;
};

Pair both(Scene s) {
  Pair p;
  p.m = build_model(s, s.dem.lambda());
  p.direct = solve_static(p.m, &p.di);
  p.m.static_solver = DemStaticSolver::amg;
  p.amg = solve_static(p.m, &p.ai);
  return p;
}

// The claims of dem/static_amg.h, checked against the direct solution x_d (whose own error is
// at most its refinement change, to first order: that is added to every allowance).
//  - the translations' max-norm error relative to the largest translation is within the stated
//    bar (iterative_error; the rotations' rotation_error is an estimate the solve does not claim
//    as a bar: it was exceeded 1.2-fold here, so forces are undetermined);
//  - the relative energy-norm error is within eps_k (energy_error): the bound
//    ||e||_K^2 <= rho_k / mu_min with mu_min CG's smallest Ritz value;
//  - the stopping tolerance was reached.
void expect_within_own_bar(const Pair& p, const char* what) {
  const Eigen::VectorXd e = p.amg - p.direct;
  const double rel_u = rel_by_kind(e, p.direct, false);
  const Eigen::SparseMatrix<double> K = assemble_stiffness(p.m);
  Eigen::VectorXd ef = e, xf = p.direct;
  for (int d = 0; d < p.m.dofs(); ++d)
    if (p.m.held[d]) ef[d] = xf[d] = 0.0;
  const double rel_energy = std::sqrt(ef.dot(K * ef) / xf.dot(K * xf));
  const double direct_bar = p.di.refinement_change;
  EXPECT_GT(p.ai.iterations, 0) << what;
  EXPECT_LE(p.ai.energy_error, kAmgEnergyTolerance) << what;
  EXPECT_LE(rel_u, p.ai.iterative_error + direct_bar) << what;
  EXPECT_LE(rel_energy, p.ai.energy_error + direct_bar) << what;
  EXPECT_TRUE(std::isnan(p.ai.refinement_change)) << what;
}

}  // namespace

// The paper's fixed beam (square_centered, 20 cells across the depth: 4.9k particles, 14.6k
// DOFs) and the same beam on the hexagonal packing with wall anchors (the odd rows' end discs
// bonded to the wall): two lattices, one with anchors condensed into the particles' 3 x 3 blocks.
TEST(StaticAmg, MatchesTheDirectSolveWithinItsOwnBar) {
  expect_within_own_bar(both(test::fixed_beam_scene(0.05)), "square_centered");
  Scene h = test::fixed_beam_scene(0.05);
  h.dem.packing = Packing::hexagonal;
  h.dem.wall_anchors = true;
  h.dem.lambdas = {0.8};
  expect_within_own_bar(both(h), "hexagonal with wall anchors");
}

// The bar where the error is far above round-off: stopped at eps_k <= 1e-6 and 1e-8 the
// max-norm error is still within the stated bar (the energy estimate alone is not enough there:
// dem/README.md, "The iterative static solve").
TEST(StaticAmg, BarHoldsAtLooseTolerances) {
  const Model m = build_model(test::fixed_beam_scene(0.05), 0.715);
  StaticSolveInfo di;
  const Eigen::VectorXd xd = solve_static(m, &di);
  for (const double tol : {1e-6, 1e-8}) {
    StaticSolveInfo ai;
    const Eigen::VectorXd xa = solve_static_amg(m, &ai, tol);
    const double rel_u = rel_by_kind(xa - xd, xd, false), rel_r = rel_by_kind(xa - xd, xd, true);
    EXPECT_LE(ai.energy_error, tol);
    EXPECT_GT(rel_u, 10 * di.refinement_change) << "the test needs an error above round-off";
    EXPECT_LE(rel_u, ai.iterative_error + di.refinement_change) << "tolerance " << tol;
    std::printf("tol %g: it %d, eps %.3g, bars %.3g / %.3g, errors %.3g / %.3g\n", tol,
                ai.iterations, ai.energy_error, ai.iterative_error, ai.rotation_error, rel_u,
                rel_r);
  }
}

// Determinism: the same model solved twice in one process gives the same bits (the multigrid's
// random start vectors are reseeded for every hierarchy, dem/amg_ml.cc).
TEST(StaticAmg, SameModelSameBits) {
  Model m = build_model(test::fixed_beam_scene(0.1), 0.715);
  m.static_solver = DemStaticSolver::amg;
  StaticSolveInfo i1, i2;
  const Eigen::VectorXd u1 = solve_static(m, &i1), u2 = solve_static(m, &i2);
  EXPECT_EQ(i1.iterations, i2.iterations);
  EXPECT_EQ((u1 - u2).lpNorm<Eigen::Infinity>(), 0.0);
}

// Rigid-body invariant of the solve itself: a load that the supports take entirely (a force on
// a held DOF only) gives u = 0 exactly (b = 0 on the free DOFs: no iteration at all).
TEST(StaticAmg, NoFreeLoadGivesZero) {
  Model m = build_model(test::fixed_beam_scene(0.1), 0.715);
  for (int d = 0; d < m.dofs(); ++d)
    if (!m.held[d]) m.f_ext[d] = 0.0;
  m.static_solver = DemStaticSolver::amg;
  StaticSolveInfo info;
  const Eigen::VectorXd u = solve_static(m, &info);
  EXPECT_EQ(u.lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_EQ(info.iterations, 0);
}

// Through the run: the displacement verdict is converged (not exact), its error bar the stated
// relative one times the largest translation, and the deflection is the direct solve's within
// that bar; forces and stresses are undetermined (no bound).
TEST(StaticAmg, RunVerdictIsConvergedWithTheStatedBar) {
  Scene s = test::fixed_beam_scene(0.05);
  const DemRun d = run_dem(s, 0.715);
  s.dem.static_solver = DemStaticSolver::amg;
  const DemRun a = run_dem(s, 0.715);
  EXPECT_EQ(d.displacement.status, Status::exact);
  EXPECT_EQ(a.displacement.status, Status::converged);
  EXPECT_GT(a.displacement.error_estimate, 0.0);
  EXPECT_NE(a.displacement.reason.find("multigrid"), std::string::npos);
  EXPECT_EQ(a.force.status, Status::undetermined);
  // uy_max_mm in mm, the error estimates in m.
  const double uy_d = d.result.metrics.at("uy_max_mm"), uy_a = a.result.metrics.at("uy_max_mm");
  EXPECT_LE(std::abs(uy_a - uy_d) * 1e-3,
            a.displacement.error_estimate + d.displacement.error_estimate);
}

// The key: default direct, "amg" taken, anything else refused naming file and key (tied DOFs,
// a rotating bearing plate, are refused at load too: tests/test_supports.cc).
TEST(StaticAmg, SceneKeyAndRefusals) {
  const std::string& base = bbm::test::kSmallColumnToml;
  EXPECT_EQ(parse_scene(base, "t.toml").dem.static_solver, DemStaticSolver::direct);
  EXPECT_EQ(parse_scene(base + "static_solver = \"amg\"\n", "t.toml").dem.static_solver,
            DemStaticSolver::amg);
  try {
    parse_scene(base + "static_solver = \"gmres\"\n", "bad.toml");
    ADD_FAILURE() << "accepted static_solver = gmres";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file().rfind("bad.toml", 0), 0u) << e.file();  // the file, then its line
    EXPECT_EQ(e.key(), "dem.static_solver");
  }
}

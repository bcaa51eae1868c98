// dem.static_solver = "amg" (dem/static_amg.h): PCG with Trilinos ML's smoothed aggregation
// against the direct solve (CHOLMOD LL^T with one refinement step) on the same model,
// each answer within the error bar the iterative solve states for itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cases/scene.h"
#include "compare/bars.h"
#include "compare/compare.h"
#include "compare/report/report.h"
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
// that bar; forces and stresses are converged too, their verdict carrying the energy-norm bound
// the bars derive from (dem/force_bounds.h).
TEST(StaticAmg, RunVerdictIsConvergedWithTheStatedBar) {
  Scene s = test::fixed_beam_scene(0.05);
  const DemRun d = run_dem(s, 0.715);
  s.dem.static_solver = DemStaticSolver::amg;
  const DemRun a = run_dem(s, 0.715);
  EXPECT_EQ(d.displacement.status, Status::exact);
  EXPECT_EQ(a.displacement.status, Status::converged);
  EXPECT_GT(a.displacement.error_estimate, 0.0);
  EXPECT_NE(a.displacement.reason.find("multigrid"), std::string::npos);
  EXPECT_EQ(a.force.status, Status::converged);
  EXPECT_GT(a.energy_error, 0.0);
  EXPECT_TRUE(std::isnan(d.energy_error));
  // uy_max_mm in mm, the error estimates in m.
  const double uy_d = d.result.metrics.at("uy_max_mm"), uy_a = a.result.metrics.at("uy_max_mm");
  EXPECT_LE(std::abs(uy_a - uy_d) * 1e-3,
            a.displacement.error_estimate + d.displacement.error_estimate);
}

// The force and stress bars through compare's windows, extremes and cuts, where the error is far
// above round-off (stopped at eps_k <= 1e-6): every metric of the iterative solve is within its
// bar of the direct solve's (whose own error, its refinement change relative to each value, is
// added). The energy norm is the solve's sqrt(rho / mu_min), mu_min its Ritz estimate.
TEST(StaticAmg, ForceBarsHoldThroughTheComparedMetrics) {
  const Scene s = test::fixed_beam_scene(0.05);
  const Model m = build_model(s, 0.715);
  StaticSolveInfo di, ai;
  const Eigen::VectorXd xd = solve_static(m, &di);
  const Eigen::VectorXd xa = solve_static_amg(m, &ai, 1e-6);
  const Result rd = post_process(m, xd), ra = post_process(m, xa);
  const compare::WindowedDem wd = compare::windowed_dem(s, m, &rd), wa = compare::windowed_dem(s, m, &ra);
  const double W = m.body.width, H = m.body.height;
  const std::vector<compare::CutQuestion> cuts{{"v_quarter_kn", 0.25 * W + 1e-7, 0.5 * H, false},
                                               {"m_mid_knm", 0.5 * W + 1e-7, 0.5 * H, true},
                                               {"m_end_knm", 0.02 * W, 0.5 * H, true}};
  auto metrics = [&](const Result& r, const compare::WindowedDem& w) {
    std::map<std::string, double> out;
    for (const char* k : {"bond_sigma_max_mpa", "bond_sigma_min_mpa", "bond_tau_max_mpa"})
      out[k] = r.metrics.at(k);
    compare::windowed_dem_metrics(w, out, {});
    for (const auto& q : cuts) {
      const auto sec = compare::dem_section(m, r, q.x0, q.yc);
      out[q.metric] = std::abs(q.moment ? sec.M : sec.V) * 1e-3;
    }
    return out;
  };
  const auto md = metrics(rd, wd), ma = metrics(ra, wa);
  const compare::DemBars bars = compare::dem_bars(m, ra, ai.energy_norm_error, wa, {}, cuts);
  int above_round_off = 0;
  for (const auto& [k, v] : md) {
    ASSERT_TRUE(bars.metric.count(k)) << k;
    const double err = std::abs(ma.at(k) - v), own = di.refinement_change * std::abs(v);
    EXPECT_LE(err, bars.metric.at(k) + own) << k;
    above_round_off += err > 100 * own;
    std::printf("%-22s error %.3g  bar %.3g\n", k.c_str(), err, bars.metric.at(k));
  }
  EXPECT_GE(above_round_off, 5) << "the test needs errors above the direct solve's round-off";
}

// Through compare_case: with the iterative solve every DEM force and stress metric is converged,
// with a finite bar, and within it of the direct solve's value; the field errors carry the FEM's
// bar plus the DEM's.
TEST(StaticAmg, CompareGivesEveryForceMetricItsBar) {
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  s.fem.refinements = 3;
  s.fem.refinements_given = true;
  compare::CompareOptions o;
  const compare::CaseComparison d = compare::compare_case(s, 0.715, o);
  s.dem.static_solver = DemStaticSolver::amg;
  const compare::CaseComparison a = compare::compare_case(s, 0.715, o);
  int forces = 0;
  for (const auto& [k, v] : a.dem_metrics) {
    const Verdict& va = a.dem_verdicts.at(k);
    EXPECT_EQ(va.status, Status::converged) << k << ": " << va.reason;
    ASSERT_TRUE(std::isfinite(va.error_estimate)) << k;
    const Verdict& vd = d.dem_verdicts.at(k);
    EXPECT_LE(std::abs(v - d.dem_metrics.at(k)), va.error_estimate + vd.error_estimate) << k;
    forces += k.find("_mm") == std::string::npos;
  }
  EXPECT_GE(forces, 10);
  for (const auto& [k, v] : a.comparison_verdicts)
    if (d.comparison_verdicts.at(k).gateable()) {
      EXPECT_TRUE(v.gateable()) << k << ": " << v.reason;
      EXPECT_GE(v.error_estimate, d.comparison_verdicts.at(k).error_estimate) << k;
    }
}

// results.json says what the force verdict's one number is: for the iterative solve the
// energy-norm error in J^1/2 (the number every metric's bar is derived from, also given as
// energy_norm_error_J05), for the direct solve a fraction of each value. A reader must not take
// J^1/2 for a fraction.
TEST(StaticAmg, ResultsJsonNamesWhatTheForceBarIs) {
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  s.dem.static_solver = DemStaticSolver::amg;
  const dem::DemRun a = dem::run_dem(s, 0.715);
  const nlohmann::json ja = compare::dem_result_json(s, 0.715, a)["dem"];
  ASSERT_TRUE(ja.contains("energy_norm_error_J05")) << ja.dump();
  EXPECT_GT(ja["energy_norm_error_J05"].get<double>(), 0.0);
  EXPECT_EQ(ja["force_verdict"]["error_estimate"].get<double>(),
            ja["energy_norm_error_J05"].get<double>());
  EXPECT_NE(ja["force_verdict"]["error_estimate_is"].get<std::string>().find("J^1/2"),
            std::string::npos);
  s.dem.static_solver = DemStaticSolver::direct;
  const nlohmann::json jd = compare::dem_result_json(s, 0.715, dem::run_dem(s, 0.715))["dem"];
  EXPECT_FALSE(jd.contains("energy_norm_error_J05"));
  EXPECT_NE(jd["force_verdict"]["error_estimate_is"].get<std::string>().find("relative"),
            std::string::npos);
}

// The key: default direct, "amg" taken, anything else refused naming file and key (tied DOFs,
// a rotating bearing plate, are refused at load too: tests/test_supports.cc).
TEST(StaticAmg, SceneKeyAndRefusals) {
  const std::string& base = bbm::test::kSmallColumnToml;
  EXPECT_EQ(parse_scene(base, "t.toml").dem.static_solver, DemStaticSolver::automatic);
  EXPECT_EQ(parse_scene(base + "static_solver = \"auto\"\n", "t.toml").dem.static_solver,
            DemStaticSolver::automatic);
  EXPECT_EQ(parse_scene(base + "static_solver = \"direct\"\n", "t.toml").dem.static_solver,
            DemStaticSolver::direct);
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

// "auto" (the default): the direct solve below kAutoAmgParticles, the iterative one from there
// on unless ties need the direct one; an explicit ask is kept at any size. Through build_model:
// the shipped fixed beam (1 271 particles) solves directly, the same beam at 500k particles
// (spacing 1/205 of the depth: 1 231 x 206 + 1 230 x 205 = 505 736 discs) iteratively.
TEST(StaticAmg, AutoChoosesBySize) {
  using S = DemStaticSolver;
  EXPECT_EQ(resolve_static_solver(S::automatic, kAutoAmgParticles - 1, false), S::direct);
  EXPECT_EQ(resolve_static_solver(S::automatic, kAutoAmgParticles, false), S::amg);
  EXPECT_EQ(resolve_static_solver(S::automatic, kAutoAmgParticles, true), S::direct);
  EXPECT_EQ(resolve_static_solver(S::amg, 10, false), S::amg);
  EXPECT_EQ(resolve_static_solver(S::direct, 10 * kAutoAmgParticles, false), S::direct);
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  ASSERT_EQ(s.dem.static_solver, S::automatic);
  EXPECT_EQ(build_model(s, 0.715).static_solver, S::direct);
  s.dem.spacing = s.geometry.height / 205.0;
  const Model big = build_model(s, 0.715);
  ASSERT_GE(big.particles.size(), kAutoAmgParticles);
  EXPECT_EQ(big.static_solver, S::amg);
}

// Explicit dynamics: amplification of both schemes on one damped oscillator against the closed
// forms derived by hand, the stability bounds, convergence to the static state, blow-up
// detection, thread determinism and the matrix-free kernel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "cases/scene.h"
#include "dem/explicit.h"
#include "dem/force_bounds.h"
#include "dem/model.h"
#include "dense_spectrum.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

// Closed forms of the 2 x 2 amplification matrices in (x, dt v), W = omega dt (derived by hand
// from the update rules; see dem/explicit.h):
//   central differences: tr = 2 - W^2 - 2 zeta W,   det = 1 - 2 zeta W
//   printed eqs. (2)-(4): tr = 2 - W^2/2 - 2 zeta W, det = 1 - 2 zeta W + W^2/2
double radius_by_hand(bool printed, double W, double zeta) {
  const double tr = printed ? 2 - W * W / 2 - 2 * zeta * W : 2 - W * W - 2 * zeta * W;
  const double det = printed ? 1 - 2 * zeta * W + W * W / 2 : 1 - 2 * zeta * W;
  const double disc = tr * tr - 4 * det;
  if (disc < 0) return std::sqrt(det);
  return std::max(std::abs(tr + std::sqrt(disc)), std::abs(tr - std::sqrt(disc))) / 2;
}

// One DOF: m = 1, k = omega^2, c = 2 zeta omega (all as mass-proportional alpha), load k so
// that the equilibrium is x = 1. Returns the measured growth of |(x - 1, dt v)| per step,
// averaged over steps [n/2, n] (so the transient of the non-dominant eigenvalue has died).
double measured_growth(Integrator s, double W, double zeta, int n) {
  const double omega = 1.0, dt = W / omega;
  ExplicitSystem sys;
  sys.dofs = 1;
  sys.inv_mass = Eigen::VectorXd::Ones(1);
  sys.residual_weight = Eigen::VectorXd::Ones(1);
  sys.f_ext = Eigen::VectorXd::Constant(1, omega * omega);
  sys.stiffness_times = [omega](const double* w, double* f) { f[0] = omega * omega * w[0]; };
  ExplicitOptions o;
  o.scheme = s;
  o.dt = dt;
  o.damping.alpha = 2 * zeta * omega;
  o.residual_tol = 0;  // never converged: run all n steps
  o.max_steps = n;
  o.check_every = n;
  o.blowup_factor = INFINITY;  // this test measures the growth itself
  o.frame_every = 1;
  std::vector<double> norms;
  o.on_frame = [&](long, const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    norms.push_back(std::hypot(u[0] - 1.0, dt * v[0]));
  };
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1), v = Eigen::VectorXd::Zero(1);
  integrate(sys, o, u, v);
  // Complex pairs rotate the state, so |s_k| wobbles; a log-linear fit over many steps gives
  // the rate to about 1/n.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (int k = n / 2; k < n; ++k) {
    const double y = std::log(norms[k]);
    sx += k;
    sy += y;
    sxx += double(k) * k;
    sxy += k * y;
    ++m;
  }
  return std::exp((m * sxy - sx * sy) / (m * sxx - sx * sx));
}

}  // namespace

// The library's closed forms agree with the ones derived here.
TEST(Explicit, AmplificationClosedForms) {
  for (double W : {0.1, 0.9, 1.7, 2.3})
    for (double z : {0.0, 0.05, 0.3}) {
      EXPECT_NEAR(amplification_radius(Integrator::central_difference, W, z),
                  radius_by_hand(false, W, z), 1e-14);
      EXPECT_NEAR(amplification_radius(Integrator::printed_eq2_4, W, z),
                  radius_by_hand(true, W, z), 1e-14);
    }
}

// Measured growth per step equals the spectral radius of the amplification matrix, below and
// above the bound, for both schemes. Tolerance 1e-2: the log-linear fit over 200 steps of a
// rotating (complex-pair) state.
TEST(Explicit, MeasuredGrowthMatchesAmplificationMatrix) {
  struct Case {
    Integrator s;
    double W, zeta;
  };
  const Case cases[] = {
      {Integrator::central_difference, 1.0, 0.05},  // stable: |z| = sqrt(1 - 2 zeta W) < 1
      {Integrator::central_difference, 1.9, 0.0},   // stable, undamped: |z| = 1
      {Integrator::central_difference, 2.1, 0.0},   // beyond 2: grows
      {Integrator::central_difference, 1.95, 0.1},  // beyond 2 (sqrt(1.01) - 0.1) = 1.81
      {Integrator::printed_eq2_4, 0.5, 0.0},        // undamped printed scheme: grows anyway
      {Integrator::printed_eq2_4, 0.3, 0.2},        // W < 4 zeta = 0.8: stable
      {Integrator::printed_eq2_4, 1.0, 0.2},        // W > 4 zeta: grows
  };
  for (const Case& c : cases) {
    const double expected = radius_by_hand(c.s == Integrator::printed_eq2_4, c.W, c.zeta);
    const double got = measured_growth(c.s, c.W, c.zeta, 200);
    EXPECT_NEAR(got, expected, 1e-2) << integrator_name(c.s) << " W " << c.W << " z " << c.zeta;
  }
}

// The stated bounds separate stable from unstable: 0.5 % below the bound the radius is <= 1,
// 0.5 % above it is > 1.
TEST(Explicit, StabilityBoundsAreSharp) {
  for (double z : {0.0, 0.02, 0.2, 0.6}) {
    const double Wc = critical_omega_dt(Integrator::central_difference, z);
    EXPECT_NEAR(Wc, 2 * (std::sqrt(1 + z * z) - z), 1e-15);
    EXPECT_LE(radius_by_hand(false, 0.995 * Wc, z), 1.0 + 1e-12) << z;
    EXPECT_GT(radius_by_hand(false, 1.005 * Wc, z), 1.0) << z;
  }
  for (double z : {0.05, 0.2, 0.45, 0.8}) {
    const double Wc = critical_omega_dt(Integrator::printed_eq2_4, z);
    EXPECT_NEAR(Wc, std::min(4 * z, 1 / z), 1e-15);
    EXPECT_LE(radius_by_hand(true, 0.995 * Wc, z), 1.0 + 1e-12) << z;
    EXPECT_GT(radius_by_hand(true, 1.005 * Wc, z), 1.0) << z;
  }
  EXPECT_EQ(critical_omega_dt(Integrator::printed_eq2_4, 0.0), 0.0);  // never stable undamped
}

namespace {

Scene load(const char* name) {
  return load_scene(std::string(BBM_SOURCE_DIR "/cases/") + name);
}

}  // namespace

// The matrix-free kernel gives the same forces as the reference bond loop, and bitwise the same
// with 1 and 2 threads.
TEST(Explicit, KernelMatchesReferenceAndIsThreadDeterministic) {
  const Model m = build_model(load("fixed_beam.toml"), 0.715);
  const BondKernel k = BondKernel::build(m);
  EXPECT_EQ(k.size(), m.bonds.size());
  const Eigen::VectorXd u = Eigen::VectorXd::Random(m.dofs()) * 1e-4;
  Eigen::VectorXd f_ref, f1(m.dofs()), f2(m.dofs());
  internal_forces(m, u, f_ref);
  k.apply(u.data(), f1.data(), 1);
  k.apply(u.data(), f2.data(), 2);
  EXPECT_LT((f1 - f_ref).norm(), 1e-12 * f_ref.norm());
  for (int d = 0; d < m.dofs(); ++d) ASSERT_EQ(f1[d], f2[d]) << d;
  // Slab invariants: internal bonds stay in their slab; interface bonds join neighbours, so
  // no two tasks of one phase touch the same particle.
  ASSERT_GT(k.bands, 1);
  std::vector<int> slab_of(m.particles.size(), -1);
  for (int g = 0; g < k.bands; ++g)
    for (int q = k.band_dof_start[g]; q < k.band_dof_start[g + 1]; ++q)
      slab_of[k.band_dofs[q] / 3] = g;
  for (int g = 0; g < k.bands; ++g)
    for (int t = k.group_start[g]; t < k.group_start[g + 1]; ++t) {
      EXPECT_EQ(slab_of[k.i[t]], g);
      EXPECT_EQ(slab_of[k.j[t]], g);
    }
  for (int q = 0; q + 1 < k.bands; ++q)
    for (int t = k.group_start[k.bands + q]; t < k.group_start[k.bands + q + 1]; ++t) {
      EXPECT_EQ(std::min(slab_of[k.i[t]], slab_of[k.j[t]]), q);
      EXPECT_EQ(std::max(slab_of[k.i[t]], slab_of[k.j[t]]), q + 1);
    }
}

// The lumped spectrum brackets: omega_max^2 >= every Rayleigh quotient u'Ku / u'Mu, and
// omega_min^2 <= them (tested on random vectors and on the static solution). For the fixed beam
// under a uniform load the static deflection is Rayleigh's classic trial shape for the first
// bending mode, so its quotient is close above omega_min^2 (within 20 % here).
TEST(Explicit, SpectrumBracketsRayleighQuotients) {
  const Model m = build_model(load("fixed_beam.toml"), 0.715);
  const Spectrum sp = estimate_spectrum(m);
  const BondKernel k = BondKernel::build(m);
  const ExplicitSystem sys = explicit_system(m, k, 1);
  auto rq = [&](Eigen::VectorXd u) {
    for (int d = 0; d < m.dofs(); ++d)
      if (sys.inv_mass[d] == 0) u[d] = 0;
    Eigen::VectorXd f(m.dofs());
    k.apply(u.data(), f.data(), 1);
    double um = 0;
    for (int d = 0; d < m.dofs(); ++d)
      if (sys.inv_mass[d] > 0) um += u[d] * u[d] / sys.inv_mass[d];
    return u.dot(f) / um;
  };
  for (int t = 0; t < 5; ++t) {
    const double q = rq(Eigen::VectorXd::Random(m.dofs()));
    EXPECT_LE(q, sp.omega_max * sp.omega_max * (1 + 1e-6));
    EXPECT_GE(q, sp.omega_min * sp.omega_min * (1 - 1e-6));
  }
  const double qs = rq(solve_static(m));
  EXPECT_GE(qs, sp.omega_min * sp.omega_min * (1 - 1e-6));
  EXPECT_LT(qs, 1.2 * sp.omega_min * sp.omega_min);
}

// Above the bound the run stops as unstable, with a message naming dt / dt_crit and the
// damping, within a few hundred steps, and nothing non-finite escapes. (Until issue 11 this was
// a SolverError thrown out of run_explicit; the run is now returned as failed so the reports can
// mark it before the command exits 3.)
TEST(Explicit, InstabilityIsDetectedEarly) {
  const Scene sc = load("fixed_beam.toml");
  for (double factor : {1.05, 1.5}) {
    const ExplicitRun run = run_explicit(sc, 0.715, Integrator::central_difference, 1,
                                         [&](ExplicitOptions& o, const Model&) {
                                           o.dt *= factor / sc.dem.dt_factor;
                                         });
    ASSERT_EQ(run.stats.outcome, Outcome::unstable) << factor;
    EXPECT_TRUE(run.failed());
    const std::string msg = run.failure_message(sc.name, 1e-6, 100);
    EXPECT_NE(msg.find("unstable"), std::string::npos) << msg;
    EXPECT_NE(msg.find("dt_crit"), std::string::npos) << msg;
    EXPECT_NE(msg.find("alpha"), std::string::npos) << msg;
    EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 0) << msg;
    EXPECT_LT(run.stats.steps, 400) << msg;
    // Above dt_crit the amplification matrix of the highest mode has radius > 1.
    EXPECT_GT(run.predicted_radius, 1.0);
  }
}

// The predicted radius crosses 1 at dt_crit (both schemes, default damping): 1 % below it the
// largest amplification radius over the spectrum is <= 1, 1 % above it is > 1 (the bound is the
// smallest per-mode bound, so some mode goes unstable just above it).
TEST(Explicit, PredictedRadiusCrossesOneAtDtCrit) {
  const Model m = build_model(load("fixed_beam.toml"), 0.715);
  const Spectrum sp = estimate_spectrum(m);
  for (Integrator s : {Integrator::central_difference, Integrator::printed_eq2_4}) {
    const Damping d = default_damping(s, sp);
    const double dc = critical_dt(s, d, sp.omega_min, sp.omega_max);
    EXPECT_LE(predicted_radius(s, d, 0.99 * dc, sp.omega_min, sp.omega_max), 1.0 + 1e-12);
    EXPECT_GT(predicted_radius(s, d, 1.01 * dc, sp.omega_min, sp.omega_max), 1.0);
  }
}

// A run stopped at max_steps is not converged, says so, and is not thrown.
TEST(Explicit, MaxStepsIsNotConverged) {
  Scene sc = load("fixed_beam.toml");
  sc.dem.max_steps = 100;
  const ExplicitRun run = run_explicit(sc, 0.715, Integrator::central_difference);
  EXPECT_EQ(run.stats.outcome, Outcome::max_steps);
  EXPECT_EQ(run.stats.steps, 100);
  EXPECT_GT(run.stats.residual, sc.dem.residual_tol);
  const std::string msg = run.failure_message(sc.name, sc.dem.residual_tol, 100);
  EXPECT_NE(msg.find("dem.max_steps = 100"), std::string::npos) << msg;
  EXPECT_NE(msg.find("raise dem.max_steps"), std::string::npos) << msg;
}

// The displacement bound |u_d - u*_d| <= |M^-1/2 r| / (omega_min^2 sqrt(m_d)) (dem/README.md)
// holds against the static solution of the same model, on the fixed beam and the column,
// at the default residual tolerance and at a loose one (1e-3, where the error is visible).
TEST(Explicit, DisplacementErrorBoundHolds) {
  for (const char* name : {"fixed_beam.toml", "axial_mesh2.toml"})
    for (double tol : {1e-6, 1e-3}) {
      Scene sc = load(name);
      sc.dem.residual_tol = tol;
      const Result st = run_static(sc, sc.dem.lambda());
      const ExplicitRun ex = run_explicit(sc, sc.dem.lambda(), Integrator::central_difference);
      ASSERT_EQ(ex.stats.outcome, Outcome::converged);
      double worst = 0;
      for (int d = 0; d < st.u.size(); ++d)
        if (d % 3 != 2) worst = std::max(worst, std::abs(ex.result.u[d] - st.u[d]));
      EXPECT_LE(worst, ex.translation_error) << name << " tol " << tol;
      EXPECT_GT(worst, 0.0);
    }
}

// The energy-norm bound |u - u*|_K <= |M^-1/2 r| / omega_min, and through it every bond force
// and particle stress bar (dem/force_bounds.h), hold against the static solution of the same
// model at the default and a loose residual tolerance.
TEST(Explicit, ForceErrorBoundsHold) {
  for (const char* name : {"fixed_beam.toml", "axial_mesh2.toml"})
    for (double tol : {1e-6, 1e-3}) {
      Scene sc = load(name);
      sc.dem.residual_tol = tol;
      const Model m = build_model(sc, sc.dem.lambda());
      const Eigen::VectorXd us = solve_static(m);
      const Result st = post_process(m, us);
      const ExplicitRun ex = run_explicit(sc, sc.dem.lambda(), Integrator::central_difference);
      ASSERT_EQ(ex.stats.outcome, Outcome::converged);
      Eigen::VectorXd e = ex.result.u - us;
      const Eigen::SparseMatrix<double> K = assemble_stiffness(m);
      EXPECT_LE(std::sqrt(e.dot(K * e)), ex.energy_error) << name << " tol " << tol;
      const ForceBars f = force_bars(m, ex.result, ex.energy_error);
      double worst = 0;  // the largest |error| / bar
      for (int b = 0; b < m.bonds.size(); ++b)
        for (auto [x, y, bar] : {std::tuple{ex.result.bonds.N[b], st.bonds.N[b], f.bonds.N[b]},
                                 std::tuple{ex.result.bonds.Mi[b], st.bonds.Mi[b], f.bonds.Mi[b]},
                                 std::tuple{ex.result.bonds.sigma_max[b], st.bonds.sigma_max[b],
                                            f.bonds.sigma_max[b]},
                                 std::tuple{ex.result.bonds.tau[b], st.bonds.tau[b], f.bonds.tau[b]}})
          worst = std::max(worst, std::abs(x - y) / bar);
      for (int k = 0; k < m.particles.size(); ++k)
        for (auto [x, y, bar] :
             {std::tuple{ex.result.stress.xx[k], st.stress.xx[k], f.stress.xx[k]},
              std::tuple{ex.result.consistent.yy[k], st.consistent.yy[k], f.consistent.yy[k]},
              std::tuple{ex.result.consistent.xy[k], st.consistent.xy[k], f.consistent.xy[k]}})
          worst = std::max(worst, std::abs(x - y) / bar);
      EXPECT_LE(worst, 1.0) << name << " tol " << tol;
      EXPECT_GT(worst, 0.0) << name << " tol " << tol;
    }
}

// Slow growth: the printed scheme with mass damping only (beta = 0) at 1.05 times the true
// critical step (from a dense eigensolve: since issue 13 dt_crit comes from a proven upper bound
// on omega_max, and 1.05 dt_crit can still be stable) grows by about 5e-4 per step; the window test stops it while the residual is
// still below the load (a criterion on the residual's size alone would not fire for ~20 000
// more steps), naming the slow growth.
TEST(Explicit, SlowGrowthIsDetected) {
  const Scene sc = parse_scene(
      "[geometry]\nwidth = 1.0\nheight = 1.0\nthickness = 1.0\n"
      "[material]\nyoung = 30e9\npoisson = 0.25\n[supports]\nbottom = \"fixed\"\n"
      "[loads.top]\ntotal_force = [1e6, -1e6]\n"
      "[dem]\npacking = \"square\"\nspacing = 0.25\nlambda = 0.7\nsolver = \"explicit\"\n"
      "integrator = \"printed\"\nbeta = 0.0\n",
      "block.toml");
  const test::Dense exact = test::dense_spectrum(build_model(sc, 0.7));
  double radius = 0;
  const ExplicitRun run = run_explicit(
      sc, 0.7, Integrator::printed_eq2_4, 1, [&](ExplicitOptions& o, const Model&) {
        o.dt = 1.05 * critical_dt(Integrator::printed_eq2_4, o.damping, exact.omega_min,
                                  exact.omega_max);
        radius = predicted_radius(Integrator::printed_eq2_4, o.damping, o.dt, exact.omega_min,
                                  exact.omega_max);
      });
  ASSERT_EQ(run.stats.outcome, Outcome::unstable);
  EXPECT_NE(run.stats.failure.find("slow growth"), std::string::npos) << run.stats.failure;
  EXPECT_LT(run.stats.residual, 1.0);
  EXPECT_GT(radius, 1.0);
  EXPECT_LT(radius, 1.001);
  EXPECT_GT(run.predicted_radius, 1.0);  // over [omega_min, the bound]: no smaller
}

// One and two threads give bitwise identical explicit runs.
TEST(Explicit, TwoThreadsGiveIdenticalResults) {
  const Scene sc = load("fixed_beam.toml");
  const ExplicitRun a = run_explicit(sc, 0.715, Integrator::central_difference, 1);
  const ExplicitRun b = run_explicit(sc, 0.715, Integrator::central_difference, 2);
  ASSERT_EQ(a.stats.steps, b.stats.steps);
  for (int d = 0; d < a.result.u.size(); ++d) ASSERT_EQ(a.result.u[d], b.result.u[d]) << d;
}

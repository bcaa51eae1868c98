// The explicit integrator (dem/explicit.h, integrate): the passes over the DOFs, the residual
// checks with their instability tests, and the two schemes' time-step loops.
#include "dem/explicit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace bbm::dem {

namespace {

// The passes over every DOF of the system, on nt threads.
struct DofPasses {
  const ExplicitSystem& sys;
  int n = 0, nt = 1, parts = 0;
  mutable std::vector<double> partial;

  DofPasses(const ExplicitSystem& s, int threads)
      : sys(s), n(s.dofs), nt(threads), parts(static_cast<int>(s.part_start.size()) - 1),
        partial(std::max(parts, 0)) {}

  // An elementwise pass over every DOF: on more than one thread slab by slab as the kernel
  // (ExplicitSystem::part_start), else by index. Same values either way.
  template <class Body>
  void each(Body&& body) const {
    if (nt > 1 && parts > 0) {
      const int* start = sys.part_start.data();
      const int32_t* dofs = sys.part_dofs.data();
#pragma omp parallel for num_threads(nt) schedule(static)
      for (int g = 0; g < parts; ++g)
        for (int q = start[g]; q < start[g + 1]; ++q) body(dofs[q]);
      return;
    }
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
    for (int d = 0; d < n; ++d) body(d);
  }

  // A sum over every DOF, deterministic on any thread count: per slab in the slab's DOF order,
  // the slabs' sums then added in slab order (one thread or many: the same order). Without
  // slabs, one sum in DOF order.
  template <class Term>
  double sum(Term&& term) const {
    double t = 0;
    if (parts > 0) {
      const int* start = sys.part_start.data();
      const int32_t* dofs = sys.part_dofs.data();
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
      for (int g = 0; g < parts; ++g) {
        double sg = 0;
        for (int q = start[g]; q < start[g + 1]; ++q) sg += term(dofs[q]);
        partial[g] = sg;
      }
      for (int g = 0; g < parts; ++g) t += partial[g];
      return t;
    }
    for (int d = 0; d < n; ++d) t += term(d);
    return t;
  }
};

// The state the time-step loops advance and their work vectors: acceleration a, the argument
// w = u + beta v of the stiffness, the forces f = K w, the half-step velocity vh.
struct State {
  Eigen::VectorXd& u;
  Eigen::VectorXd& v;
  Eigen::VectorXd a, w, f, vh;
};

// The residual checks of a run and what they conclude: the latest residual r, an instability,
// convergence.
struct Monitor {
  const ExplicitSystem& sys;
  const ExplicitOptions& o;
  const DofPasses& pass;
  const State& s;
  ExplicitStats& st;
  double fnorm = 0;   // the weighted load over the free DOFs
  double r = 0;       // the latest relative residual
  double blowup = 0;  // the residual that counts as a blow-up
  bool unstable = false;
  // Window maxima of the residual for the slow-growth test (dem/README.md, "Instability").
  std::vector<double> window_max{};
  long window_start = 0;
  double current_max = 0;
  Eigen::VectorXd ku{};

  // Relative residual |f_ext - K u| / |f_ext| over free DOFs, weighted; `ku` is K u. A
  // non-finite u or v anywhere makes it NaN (the state check rides on the same pass, so the
  // check step needs no serial scan of the state).
  double residual(const Eigen::VectorXd& ku) const {
    const Eigen::VectorXd& im = sys.inv_mass;
    const double* fe = sys.f_ext.data();
    const double* rw = sys.residual_weight.data();
    const Eigen::VectorXd& u = s.u;
    const Eigen::VectorXd& v = s.v;
    const double r2 = pass.sum([&](int d) {
      const double bad = std::isfinite(u[d]) && std::isfinite(v[d]) ? 0.0 : NAN;
      if (!(im[d] > 0)) return bad;
      const double rd = (fe[d] - ku[d]) * rw[d];
      return rd * rd + bad;
    });
    return std::sqrt(r2) / fnorm;
  }

  // An instability ends the run (no throw): the caller reports it and fails the run.
  void fail(long step, const std::string& why) {
    const double dt = o.dt, alpha = o.damping.alpha, beta = o.damping.beta;
    std::ostringstream s;
    s << "explicit " << integrator_name(o.scheme) << " run unstable at step " << step << " ("
      << why << "): dt = " << dt << " s";
    if (o.dt_over_crit > 0) s << " = " << o.dt_over_crit << " dt_crit";
    s << ", damping alpha = " << alpha << " 1/s, beta = " << beta << " s";
    st.failure = s.str();
    unstable = true;
  }

  bool growing(long step) {
    current_max = std::max(current_max, r);
    if (o.growth_window <= 0 || step - window_start < o.growth_window) return false;
    window_max.push_back(current_max);
    current_max = 0;
    window_start = step;
    const size_t k = window_max.size();
    if (k < 3) return false;
    const double best = *std::min_element(window_max.begin(), window_max.end() - 1);
    // Round-off floor: a relative residual near 1e-13 wanders; it is not a growing mode.
    return window_max[k - 1] > window_max[k - 2] && window_max[k - 2] > window_max[k - 3] &&
           window_max[k - 1] > 2.0 * best && window_max[k - 1] > 1e-10;
  }

  // Residual check at `step` (f = K u when beta == 0); true when the run stops (converged or
  // unstable).
  bool check(long step) {
    const double beta = o.damping.beta;
    const int n = sys.dofs;
    if (beta != 0.0) {
      ku.resize(n);
      sys.stiffness_times(s.u.data(), ku.data());
    }
    r = residual(beta != 0.0 ? ku : s.f);
    st.history.emplace_back(step, r);
    if (!std::isfinite(r)) {  // includes a non-finite u or v (residual)
      fail(step, "non-finite state");
      return true;
    }
    if (r > blowup) {
      std::ostringstream s;
      s << "residual grew to " << r << " times the load";
      fail(step, s.str());
      return true;
    }
    if (growing(step)) {
      const double best = *std::min_element(window_max.begin(), window_max.end() - 1);
      std::ostringstream s;
      s << "slow growth: the largest residual of two successive windows of " << o.growth_window
        << " steps rose to " << window_max.back() << ", " << window_max.back() / best
        << " times the smallest window's " << best;
      fail(step, s.str());
      return true;
    }
    if (o.on_check) o.on_check(step, r);
    if (r < o.residual_tol) {
      st.converged = true;
      return true;
    }
    return false;
  }
};

bool frame_due(const ExplicitOptions& o, long step) {
  return o.frame_every > 0 && o.on_frame && step % o.frame_every == 0;
}

// Initial acceleration from the state given; the residual there is the first check's.
void start(const ExplicitSystem& sys, const ExplicitOptions& o, State& s, Monitor& mon) {
  const int n = sys.dofs;
  const double alpha = o.damping.alpha, beta = o.damping.beta;
  const Eigen::VectorXd& im = sys.inv_mass;
  const double* fe = sys.f_ext.data();
  Eigen::VectorXd &u = s.u, &v = s.v, &a = s.a, &w = s.w, &f = s.f;
  for (int d = 0; d < n; ++d) w[d] = u[d] + beta * v[d];
  sys.stiffness_times(w.data(), f.data());
  for (int d = 0; d < n; ++d) a[d] = im[d] * (fe[d] - f[d]) - (im[d] > 0 ? alpha * v[d] : 0.0);
  mon.r = mon.residual(f);  // exact when beta = 0 or v = 0 (from rest)
  mon.st.history.emplace_back(0, mon.r);
  mon.blowup = o.blowup_factor * std::max(1.0, mon.r);
}

// The time-step loop of central_difference; returns the last step taken. The hot loop of the
// explicit run: its passes are the lambdas of DofPasses::each, inlined in this translation unit.
long step_central_difference(const ExplicitSystem& sys, const ExplicitOptions& o,
                             const DofPasses& pass, State& s, Monitor& mon) {
  const int n = sys.dofs, nt = pass.nt;
  const double dt = o.dt, alpha = o.damping.alpha, beta = o.damping.beta;
  const Eigen::VectorXd& im = sys.inv_mass;
  const double* fe = sys.f_ext.data();
  Eigen::VectorXd &u = s.u, &v = s.v, &a = s.a, &w = s.w, &f = s.f, &vh = s.vh;
  long step = 0;
  // Velocity Verlet in its leapfrog form: the state is (u_n, vh = v_{n-1/2}); the damping
  // force uses vh. Between checks one fused pass does a_n, v_{n+1/2} and u_{n+1}; at a check
  // or frame the integer-step velocity v_n = v_{n-1/2} + dt/2 a_n is formed as well.
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
  for (int d = 0; d < n; ++d) {
    vh[d] = v[d] + 0.5 * dt * a[d];
    u[d] += dt * vh[d];
  }
  while (step < o.max_steps) {
    ++step;
    const double* wp = u.data();
    if (beta != 0.0) {
      pass.each([&](int d) { w[d] = u[d] + beta * vh[d]; });
      wp = w.data();
    }
    sys.stiffness_times(wp, f.data());
    const bool checking = step % o.check_every == 0 || step == o.max_steps;
    if (!checking && !frame_due(o, step)) {
      pass.each([&](int d) {
        const double acc = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * vh[d] : 0.0;
        vh[d] += dt * acc;
        u[d] += dt * vh[d];
      });
      continue;
    }
    pass.each([&](int d) {
      a[d] = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * vh[d] : 0.0;
      v[d] = vh[d] + 0.5 * dt * a[d];
    });
    if (frame_due(o, step)) o.on_frame(step, u, v);
    if (checking) {
      if (mon.check(step)) break;
      if (step == o.max_steps) break;
    }
    pass.each([&](int d) {
      vh[d] += dt * a[d];
      u[d] += dt * vh[d];
    });
  }
  return step;
}

// The time-step loop of printed_eq2_4; returns the last step taken.
long step_printed(const ExplicitSystem& sys, const ExplicitOptions& o, const DofPasses& pass,
                  State& s, Monitor& mon) {
  const double dt = o.dt, alpha = o.damping.alpha, beta = o.damping.beta;
  const Eigen::VectorXd& im = sys.inv_mass;
  const double* fe = sys.f_ext.data();
  Eigen::VectorXd &u = s.u, &v = s.v, &a = s.a, &w = s.w, &f = s.f;
  long step = 0;
  while (step < o.max_steps) {
    ++step;
    // Eqs. (2)-(4) as printed: u with the old velocity and acceleration, v by forward Euler.
    pass.each([&](int d) {
      u[d] += dt * v[d] + 0.5 * dt * dt * a[d];
      v[d] += dt * a[d];
      w[d] = u[d] + beta * v[d];
    });
    sys.stiffness_times(w.data(), f.data());
    pass.each(
        [&](int d) { a[d] = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * v[d] : 0.0; });
    if (frame_due(o, step)) o.on_frame(step, u, v);
    if (step % o.check_every != 0 && step != o.max_steps) continue;
    if (mon.check(step)) break;
  }
  return step;
}

}  // namespace

ExplicitStats integrate(const ExplicitSystem& sys, const ExplicitOptions& o, Eigen::VectorXd& u,
                        Eigen::VectorXd& v) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = sys.dofs;
  if (!(o.dt > 0.0) || !std::isfinite(o.dt)) throw SolverError("explicit: dt must be > 0");
  const int nt = std::max(1, o.threads);
  const Eigen::VectorXd& im = sys.inv_mass;
  const double fnorm = sys.f_ext.cwiseProduct(sys.residual_weight)
                           .cwiseProduct((im.array() > 0).cast<double>().matrix())
                           .norm();
  if (!(fnorm > 0.0)) throw SolverError("explicit: no load on a free DOF");
  if (u.size() != n) u = Eigen::VectorXd::Zero(n);
  if (v.size() != n) v = Eigen::VectorXd::Zero(n);
  State s{u, v, Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  ExplicitStats st;
  const DofPasses pass(sys, nt);
  Monitor mon{sys, o, pass, s, st};
  mon.fnorm = fnorm;

  start(sys, o, s, mon);
  const long step = o.scheme == Integrator::central_difference
                        ? step_central_difference(sys, o, pass, s, mon)
                        : step_printed(sys, o, pass, s, mon);
  st.outcome = mon.unstable ? Outcome::unstable
                            : st.converged ? Outcome::converged : Outcome::max_steps;
  st.steps = step;
  st.residual = mon.r;
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace bbm::dem

// An explicit run of a scene (dem/explicit.h, run_explicit): the model, its spectrum, the time
// step and damping, the refusal of a run that cannot settle, the integration and the error
// bounds of its answer; and the message of a failed run.
#include "dem/explicit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace bbm::dem {

std::string ExplicitRun::failure_message(const std::string& case_name, double residual_tol,
                                         long max_steps) const {
  if (!failed()) return "";
  std::ostringstream s;
  s.precision(3);
  s << case_name << ": ";
  if (stats.outcome == Outcome::unstable) {
    s << stats.failure << "; predicted amplification " << std::setprecision(8)
      << predicted_radius << std::setprecision(3) << " per step"
      << (predicted_radius > 1.0 ? " (> 1: the time step and damping have a growing mode)"
                                 : "")
      << "; lower dem.dt or dem.dt_factor, or raise dem.beta";
  } else {
    s << "explicit " << integrator_name(scheme) << " run stopped at dem.max_steps = "
      << max_steps << " with relative residual " << std::scientific << stats.residual
      << " above dem.residual_tol = " << residual_tol << std::defaultfloat
      << " (the heavy-ball optimum on this spectrum needs about " << std::lround(optimal_steps)
      << " steps); raise dem.max_steps or dem.residual_tol";
  }
  return s.str();
}

namespace {

// The integrator's options for the scene at the run's time step and damping.
ExplicitOptions explicit_options(const Scene& scene, const ExplicitRun& run, int threads) {
  const Spectrum& sp = run.spectrum;
  ExplicitOptions o;
  o.scheme = run.scheme;
  o.dt = run.dt;
  o.damping = run.damping;
  o.residual_tol = scene.dem.residual_tol;
  o.max_steps = scene.dem.max_steps;
  o.threads = threads;
  o.dt_over_crit = run.dt / run.dt_crit;
  // Half the longest natural period, in steps, and at least ten residual checks.
  o.growth_window = std::max<long>(10L * o.check_every,
                                   std::lround(M_PI / (sp.omega_min * run.dt)));
  return o;
}

// The residual falls by about the spectral radius rho per step, so reaching the tolerance takes
// about ln(tol) / ln(rho) steps. The estimate rests on the spectrum's bounds, good to a few
// per cent; a run that would need a hundred times dem.max_steps cannot end converged, and is
// refused before it starts (a dem.dt of 1e-30 s once ran 117 s to say so).
// A radius of exactly 1 is a step so small that the damping's decay rounds away.
void refuse_hopeless(const Scene& scene, const ExplicitRun& run, const ExplicitOptions& o) {
  if (run.predicted_radius > 0 && run.predicted_radius <= 1) {
    const double needed = run.predicted_radius < 1
                              ? std::log(o.residual_tol) / std::log(run.predicted_radius)
                              : INFINITY;
    if (needed > 100.0 * static_cast<double>(o.max_steps)) {
      std::ostringstream why;
      why << "the explicit run would need ";
      if (std::isfinite(needed))
        why << "about " << std::setprecision(3) << needed << " steps";
      else
        why << "unboundedly many steps (its damping's decay per step rounds to nothing)";
      why << " to settle to dem.residual_tol (dt = " << std::setprecision(3) << o.dt << " s = "
          << o.dt / run.dt_crit << " dt_crit), more than a hundred times dem.max_steps = "
          << o.max_steps << ": raise dem.dt (or leave it out for dem.dt_factor) or dem.max_steps";
      throw InputError(scene.file, scene.dem.dt ? "dem.dt" : "dem.max_steps", why.str());
    }
  }
}

// The run's result at the state u it ended in, with the error bounds of a finite one.
void finish_result(ExplicitRun& run, const BondKernel& kernel, const ExplicitSystem& sys,
                   const Eigen::VectorXd& u, int threads) {
  const Model& m = run.model;
  const Spectrum& sp = run.spectrum;
  if (u.allFinite()) {
    run.result = post_process(m, u);
    // The error bound of dem/README.md: e = u - u* = -K^-1 r on the free DOFs, so
    // |e|_M = |(M^-1/2 K M^-1/2)^-1 M^-1/2 r| <= |M^-1/2 r| / omega_min^2.
    Eigen::VectorXd ku(m.dofs());
    kernel.apply(u.data(), ku.data(), threads);
    double r2 = 0, min_mass = INFINITY;
    for (int d = 0; d < m.dofs(); ++d) {
      if (sys.inv_mass[d] == 0) continue;
      const double rd = m.f_ext[d] - ku[d];
      r2 += rd * rd * sys.inv_mass[d];
      if (d % 3 != 2) min_mass = std::min(min_mass, 1.0 / sys.inv_mass[d]);
    }
    run.error_m_norm = std::sqrt(r2) / (sp.omega_min * sp.omega_min);
    // In the energy norm: |e|_K^2 = r^T K^-1 r = s^T S^-1 s <= |s|^2 / omega_min^2, s = M^-1/2 r.
    run.energy_error = std::sqrt(r2) / sp.omega_min;
    run.translation_error = run.error_m_norm / std::sqrt(min_mass);
  } else {
    run.result.u = Eigen::VectorXd::Zero(m.dofs());  // nothing finite to report
    run.result.particles = m.particles.size();
    run.result.bond_count = m.bonds.size();
  }
}

}  // namespace

ExplicitRun run_explicit(const Scene& scene, double lambda, Integrator scheme, int threads,
                         const std::function<void(ExplicitOptions&, const Model&)>& tune,
                         OmegaMinMethod omega_min) {
  const auto t0 = std::chrono::steady_clock::now();
  ExplicitRun run;
  run.model = build_model(scene, lambda);
  const Model& m = run.model;
  run.scheme = scheme;
  const BondKernel kernel = BondKernel::build(m);
  run.spectrum = estimate_spectrum(m, kernel, omega_min, threads);
  const Spectrum& sp = run.spectrum;
  run.damping = scene_damping(scene, scheme, sp);
  run.dt_crit = critical_dt(scheme, run.damping, sp.omega_min, sp.omega_max);
  run.dt = scene.dem.dt ? *scene.dem.dt : scene.dem.dt_factor * run.dt_crit;
  run.optimal_steps = optimal_steps(sp.omega_min, sp.omega_max, scene.dem.residual_tol);
  const ExplicitSystem sys = explicit_system(m, kernel, threads);
  ExplicitOptions o = explicit_options(scene, run, threads);
  if (tune) tune(o, m);
  run.dt = o.dt;
  o.dt_over_crit = o.dt / run.dt_crit;
  run.predicted_radius = predicted_radius(scheme, o.damping, o.dt, sp.omega_min, sp.omega_max);
  refuse_hopeless(scene, run, o);
  Eigen::VectorXd u, v;
  run.setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.stats = integrate(sys, o, u, v);
  run.velocity = v;
  finish_result(run, kernel, sys, u, threads);
  run.result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

}  // namespace bbm::dem

// Explicit stability measured against the bounds dem/README.md proves ("Time step, damping").
#include <algorithm>
#include <cmath>

#include "compare/studies/failure.h"
#include "dem/model.h"

namespace bbm::compare::failure {

ExplicitCase explicit_case(const Scene& s) {
  ExplicitCase c;
  c.model = dem::build_model(s, s.dem.lambda());
  c.kernel = dem::BondKernel::build(c.model);
  c.spectrum = dem::estimate_spectrum(c.model, c.kernel);
  // The boundary a run observes is the true spectrum's, not the solver's safe bound on it
  // (dem::estimate_spectrum gives omega_max as a Collatz-Wielandt bound, above the truth).
  c.spectrum.omega_max = dem::omega_max_ritz(c.model, c.kernel);
  c.spectrum.omega_max_method = "lanczos";
  c.alpha_opt = dem::default_damping(dem::Integrator::central_difference, c.spectrum).alpha;
  c.beta_ref = 1.0 / c.spectrum.omega_max;
  return c;
}

double growth_per_step(const std::vector<std::pair<long, double>>& history) {
  if (history.size() < 4) return NAN;
  const auto& last = history.back();
  const auto& first = history[history.size() - std::max<size_t>(2, history.size() / 3)];
  if (last.first <= first.first || !(first.second > 0) || !std::isfinite(last.second)) return NAN;
  return std::pow(last.second / first.second, 1.0 / static_cast<double>(last.first - first.first));
}

StabilityPoint stability_point(const ExplicitCase& c, dem::Integrator scheme, double dt_ratio,
                               double alpha_ratio, double beta_ratio, long max_steps,
                               double residual_tol) {
  StabilityPoint p;
  p.scheme = scheme;
  p.dt_ratio = dt_ratio;
  p.alpha_ratio = alpha_ratio;
  p.beta_ratio = beta_ratio;
  const dem::Spectrum& sp = c.spectrum;
  dem::Damping d;
  d.alpha = alpha_ratio * c.alpha_opt;
  d.beta = beta_ratio * c.beta_ref;
  p.dt_crit = dem::critical_dt(scheme, d, sp.omega_min, sp.omega_max);
  // The printed scheme without damping has no stable step: scale by the central-difference one.
  const double scale =
      p.dt_crit > 0 ? p.dt_crit
                    : dem::critical_dt(dem::Integrator::central_difference, d, sp.omega_min,
                                       sp.omega_max);
  p.dt = dt_ratio * scale;
  p.predicted_radius = dem::predicted_radius(scheme, d, p.dt, sp.omega_min, sp.omega_max);
  const dem::ExplicitSystem sys = dem::explicit_system(c.model, c.kernel, 1);
  dem::ExplicitOptions o;
  o.scheme = scheme;
  o.dt = p.dt;
  o.damping = d;
  o.residual_tol = residual_tol;
  o.max_steps = max_steps;
  o.dt_over_crit = p.dt_crit > 0 ? dt_ratio : 0.0;
  // As run_explicit: the slow-growth window is half the longest natural period.
  o.growth_window =
      std::max<long>(10L * o.check_every, std::lround(M_PI / (sp.omega_min * p.dt)));
  Eigen::VectorXd u, v;
  const dem::ExplicitStats st = dem::integrate(sys, o, u, v);
  p.outcome = st.outcome;
  p.steps = st.steps;
  p.residual = st.residual;
  p.failure = st.failure;
  p.measured_growth = growth_per_step(st.history);
  return p;
}

Boundary observed_boundary(const ExplicitCase& c, dem::Integrator scheme, double alpha_ratio,
                           double beta_ratio, double lo, double hi, int bisections,
                           long max_steps) {
  Boundary b{lo, hi};
  for (int k = 0; k < bisections; ++k) {
    const double mid = 0.5 * (b.lo + b.hi);
    const StabilityPoint p =
        stability_point(c, scheme, mid, alpha_ratio, beta_ratio, max_steps);
    (p.outcome == dem::Outcome::unstable ? b.hi : b.lo) = mid;
  }
  return b;
}

}  // namespace bbm::compare::failure

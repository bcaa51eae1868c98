// The schemes' step (dem/explicit.h): their names, the critical time step, the amplification
// of a mode and the predicted rate. The kernel is in dem/bond_kernel.cc, the integrator in
// dem/integrate.cc, the run in dem/explicit_run.cc.
#include "dem/explicit.h"

#include <algorithm>
#include <cmath>

namespace bbm::dem {

const char* integrator_name(Integrator s) {
  return s == Integrator::central_difference ? "central_difference" : "printed_eq2_4";
}

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::converged: return "converged";
    case Outcome::max_steps: return "max_steps";
    case Outcome::unstable: return "unstable";
  }
  return "?";
}

double critical_omega_dt(Integrator s, double zeta) {
  if (s == Integrator::central_difference)
    return 2.0 * (std::sqrt(1.0 + zeta * zeta) - zeta);  // 1 + tr + det >= 0
  // Printed scheme: det <= 1 needs W <= 4 zeta; 1 + tr + det >= 0 needs zeta W <= 1.
  if (zeta <= 0.0) return 0.0;
  return std::min(4.0 * zeta, 1.0 / zeta);
}

double critical_dt(Integrator s, const Damping& d, double omega_min, double omega_max) {
  double best = INFINITY;
  const int n = 200;
  for (int k = 0; k <= n; ++k) {
    const double w = omega_min * std::pow(omega_max / omega_min, static_cast<double>(k) / n);
    best = std::min(best, critical_omega_dt(s, d.zeta(w)) / w);
  }
  return best;
}

double predicted_radius(Integrator s, const Damping& d, double dt, double omega_min,
                        double omega_max) {
  double worst = 0;
  const int n = 200;
  for (int k = 0; k <= n; ++k) {
    const double w = omega_min * std::pow(omega_max / omega_min, static_cast<double>(k) / n);
    worst = std::max(worst, amplification_radius(s, w * dt, d.zeta(w)));
  }
  return worst;
}

double amplification_radius(Integrator s, double W, double zeta) {
  double tr, det;
  if (s == Integrator::central_difference) {
    tr = 2.0 - W * W - 2.0 * zeta * W;
    det = 1.0 - 2.0 * zeta * W;
  } else {
    tr = 2.0 - 0.5 * W * W - 2.0 * zeta * W;
    det = 1.0 - 2.0 * zeta * W + 0.5 * W * W;
  }
  const double disc = tr * tr - 4.0 * det;
  if (disc >= 0.0) {
    const double r = std::sqrt(disc);
    return std::max(std::abs(0.5 * (tr + r)), std::abs(0.5 * (tr - r)));
  }
  return std::sqrt(det);  // complex pair: |z|^2 = det
}

double optimal_steps(double omega_min, double omega_max, double tol) {
  const double rho = (omega_max - omega_min) / (omega_max + omega_min);
  return std::log(tol) / std::log(rho);
}

}  // namespace bbm::dem

#include "dem/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dem/model.h"

namespace bbm::dem {

std::map<std::string, double> compute_metrics(const Model& m, const Result& r) {
  const Particles& p = m.particles;
  const int n = p.size();
  constexpr double inf = std::numeric_limits<double>::infinity();
  double uy_abs = 0, ux_abs = 0, sx_max = -inf, sx_min = inf, sy_max = -inf, sy_min = inf,
         txy = 0;
  double xmin = inf, xmax = -inf, ymin = inf, ymax = -inf;
  for (int k = 0; k < n; ++k) {
    uy_abs = std::max(uy_abs, std::abs(r.u[3 * k + 1]));
    ux_abs = std::max(ux_abs, std::abs(r.u[3 * k]));
    sx_max = std::max(sx_max, r.stress.xx[k]);
    sx_min = std::min(sx_min, r.stress.xx[k]);
    sy_max = std::max(sy_max, r.stress.yy[k]);
    sy_min = std::min(sy_min, r.stress.yy[k]);
    txy = std::max(txy, std::abs(r.stress.txy(k)));
    xmin = std::min(xmin, p.x[k]);
    xmax = std::max(xmax, p.x[k]);
    ymin = std::min(ymin, p.y[k]);
    ymax = std::max(ymax, p.y[k]);
  }
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  int mid = 0;
  double best = inf;
  for (int k = 0; k < n; ++k) {
    const double d = std::hypot(p.x[k] - cx, p.y[k] - cy);
    if (d < best - 1e-12) {
      best = d;
      mid = k;
    }
  }
  double top = 0;
  const auto& on_top = p.on(Edge::top);
  for (int k : on_top) top += r.u[3 * k + 1];
  if (!on_top.empty()) top /= static_cast<double>(on_top.size());

  double bmax = -inf, bmin = inf, tmax = 0, broken = 0;
  for (int b = 0; b < r.bond_count; ++b) {
    bmax = std::max(bmax, r.bonds.sigma_max[b]);
    bmin = std::min(bmin, r.bonds.sigma_min[b]);
    tmax = std::max(tmax, r.bonds.tau[b]);
    broken += r.bonds.broken[b];
  }
  std::map<std::string, double> out{
      {"uy_max_mm", uy_abs * 1e3},   {"ux_max_mm", ux_abs * 1e3},
      {"sx_max_mpa", sx_max * 1e-6}, {"sx_min_mpa", sx_min * 1e-6},
      {"sy_max_mpa", sy_max * 1e-6}, {"sy_min_mpa", sy_min * 1e-6},
      {"txy_abs_mpa", txy * 1e-6},   {"uy_top_mean_mm", top * 1e3},
      {"uy_mid_mm", r.u[3 * mid + 1] * 1e3},
      {"bonds_broken", broken}};
  if (r.bond_count > 0) {
    out["bond_sigma_max_mpa"] = bmax * 1e-6;
    out["bond_sigma_min_mpa"] = bmin * 1e-6;
    out["bond_tau_max_mpa"] = tmax * 1e-6;
  }
  return out;
}

}  // namespace bbm::dem

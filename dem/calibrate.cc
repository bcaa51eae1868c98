#include "dem/calibrate.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "cases/analytic.h"
#include "dem/model.h"

namespace bbm::dem {

double PowerFit::lambda_star() const { return std::pow(a, -1.0 / b); }

PowerFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  if (n < 2 || y.size() != n) throw InputError("", "lambdas", "a fit needs two or more values");
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t k = 0; k < n; ++k) {
    if (!(x[k] > 0) || !(y[k] > 0)) throw InputError("", "lambdas", "values must be > 0");
    const double lx = std::log(x[k]), ly = std::log(y[k]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double den = n * sxx - sx * sx;
  if (std::abs(den) < 1e-14 * n * sxx)
    throw InputError("", "lambdas", "a fit needs at least two different lambdas");
  PowerFit f;
  f.b = (n * sxy - sx * sy) / den;
  const double ln_a = (sy - f.b * sx) / n;
  f.a = std::exp(ln_a);
  double ss_res = 0, ss_tot = 0;
  const double mean = sy / n;
  for (size_t k = 0; k < n; ++k) {
    const double ly = std::log(y[k]), pred = ln_a + f.b * std::log(x[k]);
    ss_res += (ly - pred) * (ly - pred);
    ss_tot += (ly - mean) * (ly - mean);
  }
  f.r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : 1.0;
  return f;
}

double axial_ratio(const Scene& scene, double lambda) {
  const double da = axial_reference_displacement(scene);
  const Result r = run_static(scene, lambda);
  return std::abs(r.metrics.at("uy_top_mean_mm")) * 1e-3 / da;
}

Calibration calibrate(const Scene& scene, const std::vector<double>& lambdas) {
  const auto t0 = std::chrono::steady_clock::now();
  Calibration c;
  c.lambdas = lambdas;
  c.d_a_mm = axial_reference_displacement(scene) * 1e3;
  for (double lam : lambdas) {
    const Result r = run_static(scene, lam);
    c.particles = r.particles;
    c.bonds = r.bond_count;
    const double dy = std::abs(r.metrics.at("uy_top_mean_mm"));
    c.dy_mm.push_back(dy);
    c.ratios.push_back(dy / c.d_a_mm);
  }
  c.fit = fit_power_law(c.lambdas, c.ratios);
  c.lambda_star_fit = c.fit.lambda_star();

  // Root of g(lambda) = ln ratio(lambda), bracketed from the fit's estimate; the ratio falls
  // monotonically with lambda (every bond stiffness grows with it).
  auto g = [&](double lam) {
    ++c.root_solves;
    return std::log(axial_ratio(scene, lam));
  };
  double lo = std::log(c.lambda_star_fit * 0.9), hi = std::log(c.lambda_star_fit * 1.1);
  double glo = g(std::exp(lo)), ghi = g(std::exp(hi));
  for (int k = 0; k < 20 && glo * ghi > 0; ++k) {  // widen until the sign changes
    if (glo < 0) {
      lo -= 0.5;
      glo = g(std::exp(lo));
    } else {
      hi += 0.5;
      ghi = g(std::exp(hi));
    }
  }
  if (glo * ghi > 0) throw SolverError("calibrate: could not bracket ratio(lambda) = 1");
  int side = 0;
  double x = lo;
  for (int it = 0; it < 100; ++it) {
    x = (lo * ghi - hi * glo) / (ghi - glo);
    const double gx = g(std::exp(x));
    if (std::abs(gx) < 1e-12 || hi - lo < 1e-12) break;
    if (gx * ghi > 0) {  // root between lo and x
      hi = x;
      ghi = gx;
      if (side == -1) glo *= 0.5;  // Illinois: halve the stale end so it cannot stall
      side = -1;
    } else {             // root between x and hi
      lo = x;
      glo = gx;
      if (side == 1) ghi *= 0.5;
      side = 1;
    }
  }
  c.lambda_star_root = std::exp(x);
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace bbm::dem

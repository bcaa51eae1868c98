#include "dem/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "dem/explicit.h"
#include "dem/model.h"

namespace bbm::dem {

namespace {
std::string num(double v, int prec = 3) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}

// Distinct values (to 1e-3 of the radius) of one coordinate of the largest discs.
std::vector<double> levels(const Particles& p, bool along_y) {
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  std::vector<double> v;
  for (int k = 0; k < p.size(); ++k)
    if (p.r[k] >= 0.999 * rmax) v.push_back(along_y ? p.y[k] : p.x[k]);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end(),
                      [&](double a, double b) { return std::abs(a - b) < 1e-3 * rmax; }),
          v.end());
  return v;
}
}  // namespace

namespace {

// The Poisson ratio the paper's calibration rests on: its axial column and fixed beam are both
// E = 30 GPa, nu = 0.25 (PAPER_NOTES.md, sections 3 and 4).
constexpr double kPaperPoisson = 0.25;

// Timoshenko's shear deflection over the bending one, delta_s / delta_b = c (E / G) (h / L)^2
// / kappa, kappa = 5/6, with c from the closed forms of cases/analytic.h: clamped both ends
// under a uniform load 384 / (8 * 12) = 4; a cantilever under an end load 3 / 12 = 1/4; simply
// supported under a midspan load 48 / (4 * 12) = 1 (under a uniform load 0.8: the point load is
// the larger). A scene without such a form is an upper estimate ("up to"): a cantilever (one
// end edge clamped, nothing else held) the larger of its end load's 1/4 and a uniform load's
// 8 / (2 * 12) = 1/3; any other body the largest, 4. An axial column has none (E's alone).
double shear_coefficient(const Scene& s, bool& estimate) {
  estimate = false;
  switch (s.analytic) {
    case AnalyticKind::axial: return 0.0;
    case AnalyticKind::fixed_beam_uniform: return 4.0;
    case AnalyticKind::cantilever_end_load: return 0.25;
    case AnalyticKind::simply_supported: return 1.0;
    default: break;
  }
  estimate = true;
  const SupportKind l = s.support(Edge::left), r = s.support(Edge::right);
  const bool cantilever = (l == SupportKind::fixed) != (r == SupportKind::fixed) &&
                          (l == SupportKind::none || r == SupportKind::none) &&
                          s.support(Edge::top) == SupportKind::none &&
                          s.support(Edge::bottom) == SupportKind::none && s.bearings.empty();
  return cantilever ? 1.0 / 3.0 : 4.0;
}

// Plane stress under paper and column: the bonds come from E (and lambda) alone, so the DEM's
// answer is the same at any nu; the continuum's shear stiffness G = E / (2 (1 + nu)) is not. A
// deflection is delta_b + delta_s with delta_s proportional to 1 + nu, so against the paper's
// nu = 0.25 it moves by s ((1 + nu) / 1.25 - 1), s = delta_s / (delta_b + delta_s) at 0.25:
// first order in the change, exact for Timoshenko's beams.
std::vector<std::string> poisson_warnings(const Scene& s) {
  const double nu = s.material.poisson;
  bool estimate = false;
  const double c = shear_coefficient(s, estimate);
  const double span = std::max(s.geometry.width, s.geometry.height);
  const double depth = std::min(s.geometry.width, s.geometry.height);
  const double e_over_g = 2.0 * (1.0 + kPaperPoisson), kappa = 5.0 / 6.0;
  const double r = c * e_over_g * (depth / span) * (depth / span) / kappa;
  const double share = r / (1.0 + r);
  const double effect = share * ((1.0 + nu) / (1.0 + kPaperPoisson) - 1.0);
  if (std::abs(effect) <= 0.01) return {};
  return {"dem.calibration = \"" + std::string(calibration_name(s.dem.calibration)) +
          "\" sets the bonds from E alone, calibrated at nu = 0.25 (the paper's column and "
          "beam), and does not see material.poisson = " + num(nu) + ": the continuum's shear "
          "stiffness G = E / (2 (1 + nu)) is " + num(1.25 / (1.0 + nu), 4) + " times the nu = "
          "0.25 one, and with " + (estimate ? "up to " : "about ") + num(100 * share, 2) +
          " % of this scene's deflection from shear (Timoshenko, L/h = " + num(span / depth, 3) +
          ") the continuum's deflection is " + (estimate ? "up to " : "about ") +
          num(100 * std::abs(effect), 2) + " % " + (effect > 0 ? "larger" : "smaller") +
          " than at nu = 0.25, a difference the DEM cannot follow; dem.calibration = "
          "\"lattice\" or \"section\" matches E and G"};
}

}  // namespace

std::vector<std::string> plane_warnings(const Scene& s) {
  const CalibrationPolicy c = s.dem.calibration;
  if (!s.fem.plane_strain)
    return c == CalibrationPolicy::paper || c == CalibrationPolicy::column ? poisson_warnings(s)
                                                                           : std::vector<std::string>{};
  const double nu_s = s.material.poisson / (1.0 - s.material.poisson);  // nu' of the plane
  if (c == CalibrationPolicy::lattice || c == CalibrationPolicy::section) {
    // The square packings match E' and G, never nu' (their nu_xy is 0, or at most 0.22): where
    // nu' is large the clamps feel the difference. Measured (tests/test_plane_strain.cc scenes,
    // section policy): DEM/FEM of the deflection 1.002-1.003 at nu = 0.2 (nu' = 0.25),
    // 1.005-1.009 at nu = 0.3 (0.43), 1.024-1.029 at nu = 0.45 (0.82) at 10 rows and
    // 1.029-1.032 at 20 rows (a continuum's difference: it does not shrink with the spacing).
    if (s.dem.packing == Packing::hexagonal || nu_s <= 0.5) return {};
    return {"fem.plane = \"strain\": the " + std::string(packing_name(s.dem.packing)) +
            " lattice matches E' and G but cannot reach nu' = nu / (1 - nu) = " + num(nu_s) +
            " (its nu_xy is at most 0.22); at nu = 0.45 its deflection was measured 2.4-3.2 % "
            "above the FEM's (L/h = 4 and 6, 10 and 20 rows), not shrinking with the spacing; "
            "no packing reaches nu' above 1/3 (the hexagonal lattice's range is (-3/7, 1/3))"};
  }
  // In plane strain a free fibre has eps_xx = (1 - nu^2) sigma_xx / E: the continuum's bending
  // stiffness is E' = E / (1 - nu^2), its shear stiffness G is unchanged. These policies set the
  // bonds from E alone (and lambda), so the DEM's bending answer is that of plane stress.
  const double nu = s.material.poisson, f = 1.0 / (1.0 - nu * nu);
  if (f - 1.0 <= 0.01) return {};
  return {"dem.calibration = \"" + std::string(calibration_name(c)) +
          "\" sets the bonds from E alone and does not see fem.plane = \"strain\": the "
          "continuum's bending stiffness is E' = E / (1 - nu^2), E' / E = 1 / (1 - nu^2) = " +
          num(f, 4) + " (nu = " + num(nu) + "), so expect DEM/FEM of a bending deflection about " +
          num(f, 4) + " times its plane-stress value (less where shear, with G unchanged, "
          "carries part of it); dem.calibration = \"lattice\" or \"section\" matches E' and "
          "nu' = nu / (1 - nu)"};
}

int rows_across_shorter_side(const Model& m) {
  if (m.particles.size() == 0) return 0;
  return static_cast<int>(levels(m.particles, m.body.height <= m.body.width).size());
}

std::vector<std::string> warnings(const Scene& s, const Model& m, double lambda) {
  std::vector<std::string> out;
  if (!s.dem.calibration_problem.empty()) out.push_back(s.dem.calibration_problem);
  const Particles& p = m.particles;
  if (p.size() == 0) return out;
  const Geometry& g = s.geometry;
  const double side = std::min(g.width, g.height);
  const int rows = rows_across_shorter_side(m);
  if (rows < 6)
    out.push_back("only " + std::to_string(rows) + " particle rows across the " + num(side) +
                  " m " + (g.height <= g.width ? "depth" : "width") +
                  " (fewer than 6): the lattice does not resolve a stress gradient across it "
                  "(measured on mesh 2, L/h = 6: DEM/FEM deflection 27 / 48 / 60 / 75 % at 2 / "
                  "3 / 4 / 6 rows); lower dem.spacing");
  double worst = 0;
  for (int b = 0; b < m.bonds.size(); ++b) worst = std::max(worst, m.bonds.h[b] / m.bonds.l[b]);
  if (worst >= 1.0)
    out.push_back("dem.lambda = " + num(lambda) + " makes bonds as deep as long or deeper (h/l up "
                  "to " + num(worst) + "): Euler-Bernoulli bonds are out of their depth (h = 2 "
                  "lambda min(r1, r2) >= l; for equal discs lambda >= 1)");
  if (lambda < 0.5)
    out.push_back("dem.lambda = " + num(lambda) + " is below the range the paper calibrates "
                  "(0.5 to 1.0, Tables 1 and 2): no evidence for the lattice there");
  if (s.dem.packing == Packing::hexagonal) {
    const std::vector<double> ys = levels(p, true);
    if (ys.size() >= 2) {
      const double pitch = (ys.back() - ys.front()) / (ys.size() - 1);
      const double rmax = *std::max_element(p.r.begin(), p.r.end());
      const double off = pitch / (std::sqrt(3.0) * rmax) - 1.0;
      if (std::abs(off) > 0.02)
        out.push_back("hexagonal rows fitted to the height are " + num(100 * off, 2) +
                      " % off sqrt(3) r apart: the triangles are distorted (pick a spacing "
                      "whose rows fit the height)");
    }
  }
  for (const std::string& w : plane_warnings(s)) out.push_back(w);
  const auto [x0, x1] = std::minmax_element(p.x.begin(), p.x.end());
  const auto [y0, y1] = std::minmax_element(p.y.begin(), p.y.end());
  const double tol = 1e-9 * std::max(g.width, g.height);
  if (std::abs(*x0) > tol || std::abs(*x1 - g.width) > tol || std::abs(*y0) > tol ||
      std::abs(*y1 - g.height) > tol)
    out.push_back("the particle centres span [" + num(*x0, 4) + ", " + num(*x1, 4) + "] x [" +
                  num(*y0, 4) + ", " + num(*y1, 4) + "] m, not the body [0, " + num(g.width, 4) +
                  "] x [0, " + num(g.height, 4) + "] m: the depth is not resolved");
  return out;
}

std::vector<std::string> explicit_warnings(const ExplicitRun& r) {
  std::vector<std::string> out;
  const double opt = default_damping(r.scheme, r.spectrum).alpha;
  const double ratio = r.damping.alpha / opt;
  // Away from the optimum the slowest mode decays about max(ratio, 1 / ratio) times slower
  // (under-damped: its rate is alpha / 2; over-damped: omega_min^2 / alpha); measured on the
  // fixed beam at 0.99 dt_crit: 0.1 / 0.5 / 2 / 8 alpha_opt took 8.7 / 1.8 / 3.1 / 13 times the
  // steps of alpha_opt, and alpha = 0 never converged.
  if (r.damping.alpha == 0.0)
    out.push_back("explicit run without mass damping (dem.alpha = 0): the lowest modes are "
                  "barely damped, so the run may never settle; the optimum is alpha = " +
                  num(opt) + " 1/s (2 omega_min omega_max / (omega_min + omega_max))");
  else if (ratio > 3.0 || ratio < 1.0 / 3.0)
    out.push_back("dem.alpha = " + num(r.damping.alpha) + " 1/s is " + num(ratio) +
                  " times the optimum " + num(opt) + " 1/s: expect about " +
                  num(std::max(ratio, 1.0 / ratio), 2) + " times the " +
                  std::to_string(std::lround(r.optimal_steps)) +
                  " steps the optimal damping needs (bbm study --failure stability)");
  if (!r.failed() && r.stats.steps > 3.0 * r.optimal_steps)
    out.push_back("the explicit run took " + std::to_string(r.stats.steps) + " steps, " +
                  num(r.stats.steps / r.optimal_steps, 2) + " times the " +
                  std::to_string(std::lround(r.optimal_steps)) +
                  " an optimal step and damping need on this spectrum (dt = " +
                  num(r.dt / r.dt_crit, 3) + " dt_crit; dem/README.md, \"Time step\"): the "
                  "step or the damping is far from its optimum");
  return out;
}

}  // namespace bbm::dem

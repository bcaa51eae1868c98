// The verdict on one metric from its values over the levels of a study (no deal.II here).
//
// With changes d1 = v1 - v0 and d2 = v2 - v1 over the last three levels, whose mesh sizes fall
// by rho (2 for uniform refinement), the observed order is p = ln(d1 / d2) / ln(rho). The rules:
//
// 1. Converged to round-off: both changes at round-off: no mesh dependence shows above what
//    floating point leaves (a patch test, a quantity the element represents exactly, a resultant
//    that is discrete equilibrium), and the floor is the estimate. The round-off of a level is
//    cond(K) eps relative: K is assembled in floating point (entries off by about eps |K|) and that
//    perturbation moves x by up to cond(K) eps whichever solver factors it (CHOLMOD and UMFPACK
//    agree to 2e-6 on the L/h = 200 beam while both miss its exact statics by 5e-5). cond(K) is
//    estimated per level (plane_elasticity.cc); it grows about fourfold per level and with the
//    slenderness: 1e-7 at the cantilever's level 5, 3e-3 at level 4 of an L/h = 200 beam. As a
//    bound it is pessimistic (the exact resultants of those runs were off by 30-100 times less), so
//    it is used as it is: the floor is the largest cond(K) eps of the last three levels (at least
//    1e-12) times the unit's scale (the largest value of that unit in the study), and it is the
//    estimate. A floor above the tolerance is not_converged: refining adds round-off.
// 2. Singular (stress extremes only): the value grows (|d2| > |d1|, one sign, away from zero),
//    the last two observed exponents both lie within 0.15 of lambda - 1, lambda the Williams
//    exponent of the scene's corners (fem.h), and at the last two levels the extreme sits at a
//    singular corner or in the cells next to it (within 2 sqrt(2) local cell sizes). A value
//    sampled at the mesh scale near r ~ h then goes as h^(lambda - 1). The observed exponent
//    approaches lambda - 1 with an error from the next corner mode, which decays like
//    h^(Re lambda_2 - lambda_1) ~ h^0.94 here (about halving per level); 0.15 is two thirds of
//    |lambda - 1| = 0.22, so a flagged sequence grows clearly (not a bounded one, exponent
//    >= 0) and at the corner's rate, not at a crack's (-0.5). Four levels at least (two
//    exponents); fewer is undetermined, never "regular". Displacements, resultants and disc
//    averages are never singular: u ~ r^lambda is bounded and r^(lambda - 1) is integrable.
// 3. Converging: an estimate only when d1 and d2 have one sign, |d2| < |d1| and the observed
//    order lies in the admissible range [p_lo, p_hi] of the metric's kind (below). Then the
//    remaining error is bounded by the geometric tail of changes that keep shrinking at least
//    by rho^-p_lo per level:
//        |v_inf - v2| <= |d2| r / (1 - r),   r = rho^-p_lo,
//    using the smallest admissible order, not the observed one, so an observed order that is
//    still above its asymptotic value (the usual pre-asymptotic case) cannot shrink the bound.
//    Below the range, or with alternating or growing changes: undetermined, with the reason
//    and no estimate at all (the study goes on refining while it may).
// 3b. Above the range (faster than the element allows once asymptotic: pre-asymptotic, issue
//    25): the same bound at the slowest admissible order, when the evidence is a sequence and
//    not one small change: the last three changes keep one sign, both of the last two orders
//    are at least p_lo, and the order rises by no more than the margin 0.3 (the scatter of
//    observed orders from log factors and the next modes, as for the range). A tail that keeps
//    shrinking at least at rho^-p_lo per level is what the bound assumes, and a faster one
//    only makes it more conservative; two error parts of one sign make the order fall towards
//    the slower one's. One fast change after a change of the other sign, after a slow one, or
//    an order that jumps (d = b q2^k - a q1^k: a slow part of the other sign about to take
//    over, the order growing without bound as the changes near their sign change; the propped
//    cantilever's |tau_xy| window at orders 3.45 then 4.78 had an error 1.01 times the bound)
//    is a cancellation and stays undetermined. Tested as a bound against a
//    finer solve over every shipped scene and every probe (tests/test_honesty.cc).
// 4. Converged when that bound is within tol max(|v|, 1e-3 scale); not_converged (with the
//    bound in the reason) when it is not. The floor 1e-3 scale is the one below which compare/
//    takes no ratio either (a value of that size is round-off of this scene, e.g. a deflection
//    at a support).
// 5. An unknown corner exponent (Corner::lambda NaN: a clamped-free corner or a plate end of a
//    scene with an orthotropic material.stiffness, whose exponents corners.cc does not derive):
//    a stress (point, disc average or extreme) is undetermined unless rule 1 holds, never
//    singular and never bounded by a rate, since every stress rate above depends on lambda. A
//    displacement or resultant is judged on the rates of the exponents that are known (the
//    degree's, 2p, when none is), and its reason says the corner exponent is unknown: an observed
//    order at the degree's rate bounds it as in rule 3; a corner-limited order falls below the
//    range and reads undetermined.
//
// Admissible orders. With p the element degree and lambda the Williams exponent (INFINITY when
// the scene has no singular corner), the energy-norm error goes as h^m, m = min(p, lambda)
// (the corner caps it). Then, asymptotically:
//   displacement, resultant   2m   a functional of u: the primal and the dual error multiply
//                                 (Aubin-Nitsche); a point value away from the corner has the
//                                 local h^(p+1) >= h^(2m) and the corner's pollution h^(2m)
//   stress_average            m + 1/2   the disc mean of sigma is a line functional on the
//                                 circle (int_D grad u = int_dD u (x) n), whose dual solution
//                                 has a kink across the circle: its energy error goes as
//                                 h^(1/2)
//   point_stress              min(p, 2m)   the local gradient error h^p plus the pollution
//   stress_extreme            min(p, 2m, 2)   as a point stress, and a maximum sampled at the
//                                 Gauss points and vertices converges as h^2 near a smooth peak
// These are the slowest rates theory allows once asymptotic; observed orders approach them
// from above or from slightly below (fixed beam and cantilever, Q2: displacements 1.46-1.54
// at levels 4-7 for 2m = 1.56, log factors and the next corner modes), so p_lo is that rate
// minus 0.3. No metric converges faster than h^(2m) once asymptotic: h^(2p) is the
// superconvergence of nodal values, and with a singular corner the pollution error, which
// reaches every point of the body under uniform refinement (Babuska and Wahlbin's local
// estimates: local error <= local approximation + the global error in a weak norm, h^(2m)),
// caps every local quantity at h^(2 lambda). So p_hi = 2m + 0.3: a faster observed order is
// pre-asymptotic, the smooth part's change cancelling the singular part's, and one such change
// alone bounds nothing (an order of 9 is a cancellation, not convergence, issue 10; a window
// average at the clamped corner of the fixed beam at r = 0.0125 m showed h^4.5 and an error
// twice the bound an order of 0.98 gives): rule 3b asks for three changes of one sign.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "fem_reference/fem.h"

namespace bbm::fem {

namespace {

constexpr double kOrderMargin = 0.3;      // below the asymptotic rate, see above
constexpr double kExponentTolerance = 0.15;
constexpr double kCornerReach = 2.0 * 1.41421356237;  // local cell sizes (cell diagonals x2)
constexpr double kNoiseMin = 1e-12;
constexpr double kNoiseUnknown = 1e-8;  // CG + AMG: the MPI path matches the serial to 1e-8
constexpr double kFloor = 1e-3;

std::string num(double v, int digits = 3) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

std::string range_text(const std::array<double, 2>& r) {
  return "[" + num(r[0]) + ", " + num(r[1]) + "]";
}

}  // namespace

const char* kind_name(MetricKind k) {
  switch (k) {
    case MetricKind::displacement: return "displacement";
    case MetricKind::resultant: return "resultant";
    case MetricKind::stress_average: return "stress_average";
    case MetricKind::point_stress: return "point_stress";
    case MetricKind::stress_extreme: return "stress_extreme";
  }
  return "?";
}

MetricKind default_metric_kind(const std::string& name) {
  std::string n = name.rfind("field_", 0) == 0 ? name.substr(6) : name;
  if (n.rfind("uy_", 0) == 0 || n.rfind("ux_", 0) == 0) return MetricKind::displacement;
  if (n.rfind("v_", 0) == 0 || n.rfind("m_", 0) == 0 || n.rfind("n_", 0) == 0)
    return MetricKind::resultant;
  if (n.rfind("sx_mid", 0) == 0) return MetricKind::point_stress;
  return MetricKind::stress_extreme;
}

std::array<double, 2> admissible_orders(MetricKind k, int degree, double lambda) {
  const double p = degree, m = std::min(p, lambda);
  double lo = 0;
  switch (k) {
    case MetricKind::displacement:
    case MetricKind::resultant: lo = 2 * m; break;
    case MetricKind::stress_average: lo = m + 0.5; break;
    case MetricKind::point_stress: lo = std::min(p, 2 * m); break;
    case MetricKind::stress_extreme: lo = std::min({p, 2 * m, 2.0}); break;
  }
  return {lo - kOrderMargin, 2 * m + kOrderMargin};
}

ConvergedMetric analyse_convergence(const ConvergenceInput& in) {
  ConvergedMetric m;
  m.kind = in.kind;
  const size_t n = in.values.size();
  double lambda = INFINITY;
  bool unknown_corner = false;  // rule 5 (std::min would drop a NaN silently)
  for (const Corner& c : in.corners) {
    if (std::isnan(c.lambda)) unknown_corner = true;
    else lambda = std::min(lambda, c.lambda);
  }
  const bool stress = in.kind == MetricKind::point_stress ||
                      in.kind == MetricKind::stress_average ||
                      in.kind == MetricKind::stress_extreme;
  m.admissible = unknown_corner && stress ? std::array<double, 2>{NAN, NAN}
                                          : admissible_orders(in.kind, in.degree, lambda);
  auto h_at = [&](size_t k) { return k < in.h.size() ? in.h[k] : std::pow(0.5, in.levels[k]); };
  for (size_t k = 0; k < n; ++k) {
    ConvergenceRow row;
    row.level = k < in.levels.size() ? in.levels[k] : static_cast<int>(k);
    row.dofs = k < in.dofs.size() ? in.dofs[k] : 0;
    row.h = h_at(k);
    row.value = in.values[k];
    if (k < in.where.size()) row.where = in.where[k];
    if (k >= 1) row.change = in.values[k] - in.values[k - 1];
    if (k >= 2) {
      const double d1 = std::abs(m.rows[k - 1].change), d2 = std::abs(row.change);
      const double rho = h_at(k - 1) / h_at(k);
      if (d1 > 0 && d2 > 0 && rho > 1.05) row.order = std::log(d1 / d2) / std::log(rho);
    }
    m.rows.push_back(row);
  }
  Verdict& v = m.verdict;
  if (n == 0) {
    v = Verdict::with_reason(Status::undetermined, "no level solved");
    return m;
  }
  m.value = in.values.back();
  m.order = m.rows.back().order;
  v.location = m.rows.back().where;
  const Location where = v.location;
  auto undetermined = [&](const std::string& why) {
    v = Verdict::with_reason(Status::undetermined, why);
    v.location = where;
  };
  for (double x : in.values)
    if (!std::isfinite(x)) {
      undetermined("a level gave a value that is not finite");
      return m;
    }
  if (n < 3) {
    undetermined(n == 1 ? "one level: no change to judge (three levels needed)"
                        : "two levels: one change and no order (three levels needed)");
    return m;
  }
  const double scale = std::max(std::abs(m.value), in.scale);
  const double d1 = m.rows[n - 2].change, d2 = m.rows[n - 1].change;
  double noise = kNoiseMin;
  for (size_t k = n - 3; k < n; ++k)
    noise = std::max(noise, k < in.noise.size() && std::isfinite(in.noise[k])
                                ? in.noise[k]
                                : kNoiseUnknown);
  const double floor = noise * scale;
  const double allowed = in.tolerance * std::max(std::abs(m.value), kFloor * scale);
  if (std::abs(d1) <= floor && std::abs(d2) <= floor) {
    m.bound = floor;
    const std::string why = "the last changes (" + num(d1, 2) + ", " + num(d2, 2) +
                            ") are below the round-off the solves leave (cond(K) eps = " +
                            num(noise, 2) + " relative, " + num(floor, 2) + ")";
    if (floor <= allowed) {
      // Converged, not exact: the discretisation error is only hidden below the floor (a
      // slender beam's floor is 2e-5 relative), so the floor is the bound, never "exact".
      v = Verdict::converged_within(floor);
      v.location = where;
      m.extrapolated = m.value;
      v.reason = why + ": no mesh dependence shows above it (converged to round-off)";
    } else {
      undetermined("");
      v.status = Status::not_converged;
      v.reason = why + ", which is above fem.tolerance " + num(in.tolerance, 2) +
                 ": finer levels add round-off (an ill-conditioned, slender body)";
    }
    return m;
  }
  const std::string kind = kind_name(in.kind);
  if (unknown_corner && stress) {
    undetermined("the scene's corner exponent is unknown (an orthotropic material.stiffness: "
                 "the Williams exponents are the isotropic material's), and a " + kind +
                 "'s rate depends on it: no bound (changes " + num(d1) + ", " + num(d2) + ")");
    return m;
  }
  const bool one_sign = (d1 > 0) == (d2 > 0) && d1 != 0 && d2 != 0;
  const bool grows = one_sign && std::abs(d2) > std::abs(d1) && (d2 > 0) == (m.value > 0);

  if (in.kind == MetricKind::stress_extreme && grows) {
    if (!std::isfinite(lambda)) {
      undetermined("grows under refinement (changes " + num(d1) + ", " + num(d2) +
                   "), but the scene has no singular corner to explain it");
      return m;
    }
    const double expected = lambda - 1.0;
    v.expected_exponent = expected;
    if (n < 4) {
      undetermined("grows under refinement; " + std::to_string(n) +
                   " levels are too few to test for a singularity (four needed: two exponents "
                   "to compare with the corner's " + num(expected) + ")");
      v.expected_exponent = expected;
      return m;
    }
    // The exponent of growth, from the changes (a constant part of the value cancels).
    const double e1 = m.rows[n - 2].order, e2 = m.rows[n - 1].order;
    const double d0 = m.rows[n - 3].change;
    const bool three_signs = (d0 > 0) == (d1 > 0) && d0 != 0;
    double nearest = INFINITY;
    const Corner* corner = nullptr;
    bool near_both = true, located = true;
    for (size_t k = n - 2; k < n; ++k) {
      const Location& w = m.rows[k].where;
      located = located && w.known();
      double best = INFINITY;
      for (const Corner& c : in.corners) {
        const double d = w.known() ? std::hypot(w.x - c.x, w.y - c.y) : INFINITY;
        if (d < best) {
          best = d;
          if (k == n - 1) corner = &c;
        }
      }
      if (k == n - 1) nearest = best;
      if (!(best <= kCornerReach * m.rows[k].h)) near_both = false;
    }
    const bool match = std::abs(e1 - expected) <= kExponentTolerance &&
                       std::abs(e2 - expected) <= kExponentTolerance;
    std::string evidence = "grows as h^" + num(e2) + " (before h^" + num(e1) +
                           "); the strongest singular point (corner or plate end) gives h^" + num(expected) +
                           " (Williams lambda = " + num(lambda, 4) + ")";
    if (match && near_both && three_signs && corner) {
      v.status = Status::singular;
      v.observed_exponent = e2;
      v.reason = evidence + ", and the extreme sits at the corner (" + num(corner->x) + ", " +
                 num(corner->y) + ") or next to it (" + num(nearest / m.rows[n - 1].h, 2) +
                 " cell sizes away)";
      return m;
    }
    undetermined(evidence + (match ? "" : ": the exponents do not agree within 0.15") +
                 (near_both ? ""
                  : located ? "; the extreme does not sit next to a singular corner"
                            : "; where the extreme sits is not known") +
                 (three_signs ? "" : "; the changes changed sign"));
    v.observed_exponent = e2;
    v.expected_exponent = expected;
    return m;
  }

  const std::string range = range_text(m.admissible);
  const std::string what = " for a " + kind + " (Q" + std::to_string(in.degree) +
                           (std::isfinite(lambda) ? ", corner lambda " + num(lambda) : "") +
                           (unknown_corner ? ", corner exponent unknown: the degree's rates" : "") +
                           ")";
  if (!one_sign) {
    undetermined("the last two changes alternate in sign (" + num(d1) + ", " + num(d2) +
                 "): not in a monotone asymptotic range");
    return m;
  }
  if (!(std::abs(d2) < std::abs(d1))) {
    undetermined("the changes do not shrink (" + num(d1) + ", " + num(d2) + ")" +
                 (in.kind == MetricKind::stress_extreme ? "" : "; a " + kind + " is never singular"));
    return m;
  }
  const double p = m.order;
  if (!(m.admissible[0] > 0)) {
    // A point support or load (lambda = 0): the value next to it diverges like ln h, so no
    // observed order bounds the error.
    undetermined("the scene has a point support (Flamant: lambda = 0), where a " + kind +
                 " has no convergence rate to bound its error with");
    return m;
  }
  if (!(p >= m.admissible[0])) {
    undetermined("observed order " + num(p) + " below the admissible " + range + what +
                 ": pre-asymptotic or locking");
    return m;
  }
  // Rule 3b: faster than the element allows once asymptotic. Only a sequence is believed, not
  // one small change: the last three changes keep one sign and both ratios shrink at least at
  // the slowest admissible order; then the slowest order's tail bounds the rest.
  const bool fast = !(p <= m.admissible[1]);
  if (fast) {
    const double d0 = n >= 4 ? m.rows[n - 3].change : NAN;
    const double e1 = n >= 4 ? m.rows[n - 2].order : NAN;
    const bool three_one_sign = n >= 4 && d0 != 0 && (d0 > 0) == (d2 > 0);
    if (!(three_one_sign && e1 >= m.admissible[0] && p <= e1 + kOrderMargin)) {
      undetermined("observed order " + num(p) + " above the admissible " + range + what +
                   (n < 4 ? ": one fast change is no sequence (four levels needed to bound it "
                            "at the slowest admissible order)"
                    : !three_one_sign ? ": the change before it had the other sign (a "
                                        "cancellation, not a sequence)"
                    : !(e1 >= m.admissible[0])
                        ? ": the change before it shrank at order " + num(e1) +
                              ", slower than admissible (a cancellation)"
                        : ": the order jumps (" + num(e1) + " before it): the changes "
                          "accelerate towards a sign change (a cancellation), not towards "
                          "the asymptotic rate"));
      return m;
    }
  }
  const double rho = h_at(n - 2) / h_at(n - 1);
  const double r = std::pow(rho, -m.admissible[0]);
  const double bound = std::abs(d2) * r / (1.0 - r);
  m.bound = bound;
  m.extrapolated = m.value + d2 / (std::pow(rho, p) - 1.0);
  const std::string ev = "order " + num(p) +
                         (fast ? " (before it " + num(m.rows[n - 2].order) +
                                     ", three changes of one sign) above " + range +
                                     ": pre-asymptotic, bounded at the slowest admissible order"
                               : " in " + range) +
                         ", bound |d| r/(1 - r) = " +
                         num(bound, 2) + " with r = " + num(rho, 3) + "^-" +
                         num(m.admissible[0]) +
                         (unknown_corner ? " (corner exponent unknown: the degree's rates)" : "");
  if (bound <= allowed) {
    v = Verdict::converged_within(bound);
    v.location = where;
    v.reason = ev;
  } else {
    undetermined("");
    v.status = Status::not_converged;
    v.reason = ev + " (" + num(bound / std::max(std::abs(m.value), 1e-300), 2) +
               " relative) above fem.tolerance " + num(in.tolerance, 2);
  }
  return m;
}

}  // namespace bbm::fem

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
//    estimated per level (plane_elasticity_solve.cc); it grows about fourfold per level and with
//    the slenderness: 1e-7 at the cantilever's level 5, 3e-3 at level 4 of an L/h = 200 beam. As a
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

namespace {

// The smallest known Williams exponent of the scene's corners, and whether one is unknown.
struct CornerExponent {
  double lambda = INFINITY;
  bool unknown = false;  // rule 5 (std::min would drop a NaN silently)
};

CornerExponent corner_exponent(const std::vector<Corner>& corners) {
  CornerExponent e;
  for (const Corner& c : corners) {
    if (std::isnan(c.lambda)) e.unknown = true;
    else e.lambda = std::min(e.lambda, c.lambda);
  }
  return e;
}

bool is_stress(MetricKind k) {
  return k == MetricKind::point_stress || k == MetricKind::stress_average ||
         k == MetricKind::stress_extreme;
}

double h_at(const ConvergenceInput& in, size_t k) {
  return k < in.h.size() ? in.h[k] : std::pow(0.5, in.levels[k]);
}

// One row per level: its value, the change from the level before and the observed order.
std::vector<ConvergenceRow> level_rows(const ConvergenceInput& in) {
  std::vector<ConvergenceRow> rows;
  for (size_t k = 0; k < in.values.size(); ++k) {
    ConvergenceRow row;
    row.level = k < in.levels.size() ? in.levels[k] : static_cast<int>(k);
    row.dofs = k < in.dofs.size() ? in.dofs[k] : 0;
    row.h = h_at(in, k);
    row.value = in.values[k];
    if (k < in.where.size()) row.where = in.where[k];
    if (k >= 1) row.change = in.values[k] - in.values[k - 1];
    if (k >= 2) {
      const double d1 = std::abs(rows[k - 1].change), d2 = std::abs(row.change);
      const double rho = h_at(in, k - 1) / h_at(in, k);
      if (d1 > 0 && d2 > 0 && rho > 1.05) row.order = std::log(d1 / d2) / std::log(rho);
    }
    rows.push_back(row);
  }
  return rows;
}

// What the rules read: the input, the corners and the last changes (three levels at least).
struct Evidence {
  Evidence(const ConvergenceInput& in_, CornerExponent corner_) : in(in_), corner(corner_) {}
  const ConvergenceInput& in;
  CornerExponent corner;
  size_t n = 0;           // levels
  double d1 = 0, d2 = 0;  // the last two changes
  double noise = 0;       // the largest cond(K) eps of the last three levels (rule 1)
  double floor = 0;       // the round-off: noise times the unit's scale
  double allowed = 0;     // what fem.tolerance allows (rule 4)
  std::string kind;
  bool one_sign = false, grows = false;
};

Evidence evidence(const ConvergedMetric& m, const ConvergenceInput& in, CornerExponent corner) {
  Evidence e(in, corner);
  const size_t n = e.n = in.values.size();
  const double scale = std::max(std::abs(m.value), in.scale);
  e.d1 = m.rows[n - 2].change;
  e.d2 = m.rows[n - 1].change;
  double noise = kNoiseMin;
  for (size_t k = n - 3; k < n; ++k)
    noise = std::max(noise, k < in.noise.size() && std::isfinite(in.noise[k])
                                ? in.noise[k]
                                : kNoiseUnknown);
  e.noise = noise;
  e.floor = noise * scale;
  e.allowed = in.tolerance * std::max(std::abs(m.value), kFloor * scale);
  e.kind = kind_name(in.kind);
  const double d1 = e.d1, d2 = e.d2;
  e.one_sign = (d1 > 0) == (d2 > 0) && d1 != 0 && d2 != 0;
  e.grows = e.one_sign && std::abs(d2) > std::abs(d1) && (d2 > 0) == (m.value > 0);
  return e;
}

// No estimate, with the reason, at where the finest value sits.
void undetermined(ConvergedMetric& m, const std::string& why) {
  m.verdict = Verdict::with_reason(Status::undetermined, why);
  m.verdict.location = m.rows.back().where;
}

// Rule 1: both changes at round-off. False when they are not.
bool judge_round_off(ConvergedMetric& m, const Evidence& e) {
  const double d1 = e.d1, d2 = e.d2, floor = e.floor;
  if (!(std::abs(d1) <= floor && std::abs(d2) <= floor)) return false;
  Verdict& v = m.verdict;
  m.bound = floor;
  const std::string why = "the last changes (" + num(d1, 2) + ", " + num(d2, 2) +
                          ") are below the round-off the solves leave (cond(K) eps = " +
                          num(e.noise, 2) + " relative, " + num(floor, 2) + ")";
  if (floor <= e.allowed) {
    // Converged, not exact: the discretisation error is only hidden below the floor (a
    // slender beam's floor is 2e-5 relative), so the floor is the bound, never "exact".
    v = Verdict::converged_within(floor);
    v.location = m.rows.back().where;
    m.extrapolated = m.value;
    v.reason = why + ": no mesh dependence shows above it (converged to round-off)";
  } else {
    undetermined(m, "");
    v.status = Status::not_converged;
    v.reason = why + ", which is above fem.tolerance " + num(e.in.tolerance, 2) +
               ": finer levels add round-off (an ill-conditioned, slender body)";
  }
  return true;
}

// Where the extreme sat at the last two levels, against the scene's corners (rule 2).
struct CornerReach {
  double nearest = INFINITY;       // the finest level's distance to its nearest corner
  const Corner* corner = nullptr;  // that corner
  bool near_both = true;           // within kCornerReach local cell sizes at both levels
  bool located = true;             // both locations known
};

CornerReach corner_reach(const ConvergedMetric& m, const std::vector<Corner>& corners,
                         size_t n) {
  CornerReach r;
  for (size_t k = n - 2; k < n; ++k) {
    const Location& w = m.rows[k].where;
    r.located = r.located && w.known();
    double best = INFINITY;
    for (const Corner& c : corners) {
      const double d = w.known() ? std::hypot(w.x - c.x, w.y - c.y) : INFINITY;
      if (d < best) {
        best = d;
        if (k == n - 1) r.corner = &c;
      }
    }
    if (k == n - 1) r.nearest = best;
    if (!(best <= kCornerReach * m.rows[k].h)) r.near_both = false;
  }
  return r;
}

// Rule 2: a stress extreme that grows is singular, or undetermined.
void judge_growth(ConvergedMetric& m, const Evidence& e) {
  const size_t n = e.n;
  const double lambda = e.corner.lambda, d1 = e.d1, d2 = e.d2;
  Verdict& v = m.verdict;
  if (!std::isfinite(lambda)) {
    undetermined(m, "grows under refinement (changes " + num(d1) + ", " + num(d2) +
                        "), but the scene has no singular corner to explain it");
    return;
  }
  const double expected = lambda - 1.0;
  v.expected_exponent = expected;
  if (n < 4) {
    undetermined(m, "grows under refinement; " + std::to_string(n) +
                        " levels are too few to test for a singularity (four needed: two "
                        "exponents to compare with the corner's " + num(expected) + ")");
    v.expected_exponent = expected;
    return;
  }
  // The exponent of growth, from the changes (a constant part of the value cancels).
  const double e1 = m.rows[n - 2].order, e2 = m.rows[n - 1].order;
  const double d0 = m.rows[n - 3].change;
  const bool three_signs = (d0 > 0) == (d1 > 0) && d0 != 0;
  const CornerReach r = corner_reach(m, e.in.corners, n);
  const bool match = std::abs(e1 - expected) <= kExponentTolerance &&
                     std::abs(e2 - expected) <= kExponentTolerance;
  std::string evidence = "grows as h^" + num(e2) + " (before h^" + num(e1) +
                         "); the strongest singular point (corner or plate end) gives h^" + num(expected) +
                         " (Williams lambda = " + num(lambda, 4) + ")";
  if (match && r.near_both && three_signs && r.corner) {
    v.status = Status::singular;
    v.observed_exponent = e2;
    v.reason = evidence + ", and the extreme sits at the corner (" + num(r.corner->x) + ", " +
               num(r.corner->y) + ") or next to it (" + num(r.nearest / m.rows[n - 1].h, 2) +
               " cell sizes away)";
    return;
  }
  undetermined(m, evidence + (match ? "" : ": the exponents do not agree within 0.15") +
                      (r.near_both ? ""
                       : r.located ? "; the extreme does not sit next to a singular corner"
                                   : "; where the extreme sits is not known") +
                      (three_signs ? "" : "; the changes changed sign"));
  v.observed_exponent = e2;
  v.expected_exponent = expected;
}

// What a rate verdict says it was judged against: the admissible range, and for what.
struct RateWords {
  std::string range, what;
};

// Rule 3b: an order above the range bounds the error only as a sequence. True when refused.
bool refuse_fast(ConvergedMetric& m, const Evidence& e, const RateWords& w) {
  const size_t n = e.n;
  const double d2 = e.d2, p = m.order;
  const double d0 = n >= 4 ? m.rows[n - 3].change : NAN;
  const double e1 = n >= 4 ? m.rows[n - 2].order : NAN;
  const bool three_one_sign = n >= 4 && d0 != 0 && (d0 > 0) == (d2 > 0);
  if (three_one_sign && e1 >= m.admissible[0] && p <= e1 + kOrderMargin) return false;
  undetermined(m, "observed order " + num(p) + " above the admissible " + w.range + w.what +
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
  return true;
}

// Rule 4: the geometric tail at the slowest admissible order bounds the error.
void bound_by_rate(ConvergedMetric& m, const Evidence& e, const RateWords& w, bool fast) {
  const ConvergenceInput& in = e.in;
  const size_t n = e.n;
  const double d2 = e.d2, p = m.order;
  Verdict& v = m.verdict;
  const double rho = h_at(in, n - 2) / h_at(in, n - 1);
  const double r = std::pow(rho, -m.admissible[0]);
  const double bound = std::abs(d2) * r / (1.0 - r);
  m.bound = bound;
  m.extrapolated = m.value + d2 / (std::pow(rho, p) - 1.0);
  const std::string ev = "order " + num(p) +
                         (fast ? " (before it " + num(m.rows[n - 2].order) +
                                     ", three changes of one sign) above " + w.range +
                                     ": pre-asymptotic, bounded at the slowest admissible order"
                               : " in " + w.range) +
                         ", bound |d| r/(1 - r) = " +
                         num(bound, 2) + " with r = " + num(rho, 3) + "^-" +
                         num(m.admissible[0]) +
                         (e.corner.unknown ? " (corner exponent unknown: the degree's rates)" : "");
  if (bound <= e.allowed) {
    v = Verdict::converged_within(bound);
    v.location = m.rows.back().where;
    v.reason = ev;
  } else {
    undetermined(m, "");
    v.status = Status::not_converged;
    v.reason = ev + " (" + num(bound / std::max(std::abs(m.value), 1e-300), 2) +
               " relative) above fem.tolerance " + num(in.tolerance, 2);
  }
}

// Rules 3, 3b and 4: a monotone sequence at an admissible order is bounded by its tail.
void judge_rate(ConvergedMetric& m, const Evidence& e) {
  const ConvergenceInput& in = e.in;
  const double lambda = e.corner.lambda, d1 = e.d1, d2 = e.d2;
  const std::string& kind = e.kind;
  RateWords w;
  w.range = range_text(m.admissible);
  w.what = " for a " + kind + " (Q" + std::to_string(in.degree) +
           (std::isfinite(lambda) ? ", corner lambda " + num(lambda) : "") +
           (e.corner.unknown ? ", corner exponent unknown: the degree's rates" : "") + ")";
  if (!e.one_sign) {
    undetermined(m, "the last two changes alternate in sign (" + num(d1) + ", " + num(d2) +
                        "): not in a monotone asymptotic range");
    return;
  }
  if (!(std::abs(d2) < std::abs(d1))) {
    undetermined(m, "the changes do not shrink (" + num(d1) + ", " + num(d2) + ")" +
                        (in.kind == MetricKind::stress_extreme
                             ? ""
                             : "; a " + kind + " is never singular"));
    return;
  }
  const double p = m.order;
  if (!(m.admissible[0] > 0)) {
    // A point support or load (lambda = 0): the value next to it diverges like ln h, so no
    // observed order bounds the error.
    undetermined(m, "the scene has a point support (Flamant: lambda = 0), where a " + kind +
                        " has no convergence rate to bound its error with");
    return;
  }
  if (!(p >= m.admissible[0])) {
    undetermined(m, "observed order " + num(p) + " below the admissible " + w.range + w.what +
                        ": pre-asymptotic or locking");
    return;
  }
  // Rule 3b: faster than the element allows once asymptotic. Only a sequence is believed, not
  // one small change: the last three changes keep one sign and both ratios shrink at least at
  // the slowest admissible order; then the slowest order's tail bounds the rest.
  const bool fast = !(p <= m.admissible[1]);
  if (fast && refuse_fast(m, e, w)) return;
  bound_by_rate(m, e, w, fast);
}

}  // namespace

ConvergedMetric analyse_convergence(const ConvergenceInput& in) {
  ConvergedMetric m;
  m.kind = in.kind;
  const size_t n = in.values.size();
  const CornerExponent corner = corner_exponent(in.corners);
  const bool stress = is_stress(in.kind);
  m.admissible = corner.unknown && stress ? std::array<double, 2>{NAN, NAN}
                                          : admissible_orders(in.kind, in.degree, corner.lambda);
  m.rows = level_rows(in);
  if (n == 0) {
    m.verdict = Verdict::with_reason(Status::undetermined, "no level solved");
    return m;
  }
  m.value = in.values.back();
  m.order = m.rows.back().order;
  m.verdict.location = m.rows.back().where;
  for (double x : in.values)
    if (!std::isfinite(x)) {
      undetermined(m, "a level gave a value that is not finite");
      return m;
    }
  if (n < 3) {
    undetermined(m, n == 1 ? "one level: no change to judge (three levels needed)"
                           : "two levels: one change and no order (three levels needed)");
    return m;
  }
  const Evidence e = evidence(m, in, corner);
  if (judge_round_off(m, e)) return m;  // rule 1
  if (corner.unknown && stress) {        // rule 5
    undetermined(m, "the scene's corner exponent is unknown (an orthotropic material.stiffness: "
                    "the Williams exponents are the isotropic material's), and a " + e.kind +
                    "'s rate depends on it: no bound (changes " + num(e.d1) + ", " +
                    num(e.d2) + ")");
    return m;
  }
  if (in.kind == MetricKind::stress_extreme && e.grows)
    judge_growth(m, e);  // rule 2
  else
    judge_rate(m, e);    // rules 3, 3b and 4
  return m;
}

}  // namespace bbm::fem

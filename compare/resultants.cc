#include "compare/resultants.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "cases/cut_statics.h"
#include "dem/section.h"

namespace bbm::compare {

namespace {

double component(const dem::SectionForces& f, bool moment) { return moment ? f.M : f.V; }

}  // namespace

double dem_resultant(const dem::Model& m, const dem::Result& r, const ResultantQuestion& q) {
  const dem::SectionForces f =
      dem::section_forces(m, r.u, r.bonds, dem::section_cut(m, q.x, q.yc));
  return std::abs(component(f, q.moment)) * 1e-3;
}

Verdict resultant_verdict(const Scene& s, const dem::Model& m, const dem::Result& r,
                          const ResultantQuestion& q, double value, const Verdict& solve) {
  if (!solve.gateable()) return solve;
  const double solve_bar = std::isfinite(solve.error_estimate) ? solve.error_estimate : 0.0;
  std::ostringstream why;
  why << std::setprecision(3);
  const auto st = cut_statics(s, q.x, q.yc);
  if (st) {
    // Round-off of a sum of bond forces that cancels down to the resultant: 1e-9 of the load
    // scale (times the body's length for a moment), far above eps times the bonds' count and
    // far below any modelling difference (the hexagonal end load's couple was V s / 4).
    const double scale = load_scale(s) * (q.moment ? s.geometry.width : 1.0) * 1e-3;
    const double target = std::abs(q.moment ? st->M : st->V) * 1e-3;
    const double diff = std::abs(value - target), tol = solve_bar + 1e-9 * scale;
    Verdict v = solve;
    if (diff <= tol) {
      why << "equals the scene's statics " << std::setprecision(10) << target
          << std::setprecision(3) << " to " << diff << " (" << st->why << "); " << solve.reason;
    } else {  // the free body does not carry the scene's forces: a defect of the definition
      v.status = Status::converged;
      v.error_estimate = solve_bar + diff;
      why << "differs from the scene's statics " << std::setprecision(10) << target
          << std::setprecision(3) << " by " << diff << " (" << st->why
          << "): the bar covers it; " << solve.reason;
    }
    v.reason = why.str();
    return v;
  }
  const dem::SectionCut cut = dem::section_cut(m, q.x, q.yc);
  const double here = component(dem::section_forces(m, r.u, r.bonds, cut), q.moment);
  const double there = component(dem::other_side_forces(m, r.u, r.bonds, cut), q.moment);
  const double definition = std::abs(std::abs(here) - std::abs(there)) * 1e-3;
  Verdict v = Verdict::converged_within(solve_bar + definition);
  why << "statically indeterminate at this cut, so its statics cannot check the definition: "
         "the bar covers the solve ("
      << solve_bar << ") and the definition (" << definition
      << (cut.through_centres()
              ? ": the particles on the cut, given to the other side, change it by that"
              : ": no particle centre on the cut, the free body is unambiguous")
      << ")";
  if (!solve.reason.empty()) why << "; " << solve.reason;
  v.reason = why.str();
  return v;
}

}  // namespace bbm::compare

// Solver limits (issue 14, `bbm study --failure solver`): how the linear solvers behave as the
// beam grows slender. The fixed beam (h = 1 m, 10 rows, mesh 2, lambda 0.715) at L/h from 2 to
// 200:
//  * the static DEM solve and the FEM's finest level: the normwise backward error after one
//    step of iterative refinement, the change that step made (to first order the first solve's
//    forward error), a condition estimate and the round-off floor cond * eps it implies;
//  * the explicit DEM: steps to a relative residual of 1e-6 at the optimal damping against the
//    condition number of M^-1 K, kappa = (omega_max / omega_min)^2 (omega_max the solver's bound), beside the heavy-ball
//    prediction N_opt (dem::optimal_steps, ~ sqrt(kappa) ln(1/tol) / 2). Where N_opt times the
//    bonds exceeds the budget the run is not made and the point says so (a prediction only).
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <utility>

#include "cases/errors.h"
#include "compare/compare.h"
#include "compare/studies/failure.h"
#include "compare/report/failure_svg.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"

namespace bbm::compare::failure {

namespace {
using nlohmann::json;
std::string num(double v, int prec = 3) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}
}  // namespace

SolverLimitPoint solver_limit_point(double slenderness, double explicit_budget,
                                    const std::string& fem_cache_dir) {
  SolverLimitPoint p;
  p.slenderness = slenderness;
  Scene s = study_beam(slenderness, 1.0, 0.1);
  s.file = s.name = "fixed_beam_Lh" + num(slenderness, 4);
  const double eps = std::numeric_limits<double>::epsilon();
  dem::Model m;  // built once: the static solve here, then the explicit run below
  try {
    m = dem::build_model(s, s.dem.lambda());
    m.static_solver = DemStaticSolver::direct;  // this study is of the direct solve's limits
    p.particles = static_cast<long>(m.particles.size());
    p.bonds = static_cast<long>(m.bonds.size());
    dem::StaticSolveInfo info;
    dem::solve_static(m, &info, true);
    p.dem_backward_error = info.backward_error;
    p.dem_refinement_change = info.refinement_change;
    p.dem_condition = info.condition_estimate;
    p.dem_floor = info.condition_estimate * eps;
  } catch (const Error& e) {
    p.refused = std::string("DEM static: ") + e.what();
    return p;
  }
  try {
    CompareOptions o;
    o.run_dem = false;  // the FEM's levels only; the DEM's static solve is measured above
    o.fem_cache_dir = fem_cache_dir;
    const CaseComparison c = compare_case(s, s.dem.lambda(), o);
    if (!c.fem.levels.empty()) {
      const fem::LevelSummary& l = c.fem.levels.back();
      p.fem_level = l.level;
      p.fem_dofs = l.dofs;
      p.fem_backward_error = l.backward_error;
      p.fem_refinement_change = l.refinement_change;
      p.fem_condition = l.condition_estimate;
      p.fem_floor = l.condition_estimate * eps;
    }
    const auto u = c.fem.metrics.find("uy_mid_mm");
    if (u != c.fem.metrics.end()) p.fem_uy_verdict = u->second.verdict;
    p.fem_tolerance = s.fem.tolerance;
  } catch (const Error& e) {
    p.refused = std::string("FEM: ") + e.what();
  }
  // The explicit run as the solver makes it: its own spectrum (omega_max the Collatz-Wielandt
  // bound, dem/explicit.h; not the Lanczos Ritz value of the stability map, which stops
  // converging to 1e-10 from L/h = 50 here), the optimal damping, 0.99 of its dt_crit.
  try {
    ExplicitCase ec;
    ec.model = std::move(m);
    ec.kernel = dem::BondKernel::build(ec.model);
    ec.spectrum = dem::estimate_spectrum(ec.model, ec.kernel);
    ec.alpha_opt = dem::default_damping(dem::Integrator::central_difference, ec.spectrum).alpha;
    ec.beta_ref = 1.0 / ec.spectrum.omega_max;
    p.omega_min = ec.spectrum.omega_min;
    p.omega_max = ec.spectrum.omega_max;
    p.kappa = std::pow(p.omega_max / p.omega_min, 2);
    p.n_opt = dem::optimal_steps(p.omega_min, p.omega_max, 1e-6);
    if (p.n_opt * static_cast<double>(p.bonds) > explicit_budget) {
      p.explicit_note = "not run: N_opt x bonds = " + num(p.n_opt * p.bonds, 2) +
                        " bond-steps, above the study's budget of " + num(explicit_budget, 2);
    } else {
      const StabilityPoint r = stability_point(ec, dem::Integrator::central_difference, 0.99,
                                               1.0, 0.0, static_cast<long>(10 * p.n_opt));
      p.explicit_steps = r.steps;
      p.explicit_outcome = r.outcome;
      p.explicit_ran = true;
      if (r.outcome != dem::Outcome::converged)
        p.explicit_note = r.failure.empty() ? "did not converge within 10 N_opt" : r.failure;
    }
  } catch (const Error& e) {
    p.explicit_note = std::string("explicit: ") + e.what();
  }
  return p;
}

namespace {

// One L/h's row: the CSV line, the JSON point and the Markdown row.
void solver_row(double x, const SolverLimitPoint& p, json& j, std::ostringstream& csv,
                std::ostringstream& md) {
  const double ratio = p.explicit_ran ? p.explicit_steps / p.n_opt : NAN;
  const std::string st = status_name(p.fem_uy_verdict.status);
  csv << x << "," << p.particles << "," << p.bonds << "," << p.dem_backward_error << ","
      << p.dem_refinement_change << "," << p.dem_condition << "," << p.dem_floor << ","
      << p.fem_level << "," << p.fem_dofs << "," << p.fem_backward_error << ","
      << p.fem_refinement_change << "," << p.fem_condition << "," << p.fem_floor << ","
      << p.fem_tolerance << "," << st << "," << p.kappa << "," << p.n_opt << ","
      << (p.explicit_ran ? std::to_string(p.explicit_steps) : "") << "," << ratio << ",\""
      << p.explicit_note << "\",\"" << p.refused << "\"\n";
  j["points"].push_back(
      {{"slenderness", x}, {"particles", p.particles}, {"bonds", p.bonds},
       {"dem_backward_error", finite_or_null(p.dem_backward_error)},
       {"dem_refinement_change", finite_or_null(p.dem_refinement_change)},
       {"dem_condition", finite_or_null(p.dem_condition)},
       {"fem_level", p.fem_level}, {"fem_dofs", p.fem_dofs},
       {"fem_backward_error", finite_or_null(p.fem_backward_error)},
       {"fem_refinement_change", finite_or_null(p.fem_refinement_change)},
       {"fem_condition", finite_or_null(p.fem_condition)},
       {"fem_tolerance", p.fem_tolerance}, {"fem_uy_status", st},
       {"fem_uy_reason", p.fem_uy_verdict.reason}, {"kappa", finite_or_null(p.kappa)},
       {"n_opt", finite_or_null(p.n_opt)},
       {"explicit_steps", p.explicit_ran ? json(p.explicit_steps) : json()},
       {"explicit_note", p.explicit_note}, {"refused", p.refused}});
  md << "| " << x << " | " << p.particles << " | " << num(p.dem_backward_error, 2) << " | "
     << num(p.dem_refinement_change, 2) << " | " << num(p.dem_condition, 2) << " | "
     << p.fem_level << " (" << p.fem_dofs << ") | " << num(p.fem_backward_error, 2) << " | "
     << num(p.fem_refinement_change, 2) << " | " << num(p.fem_condition, 2) << " | "
     << num(p.fem_floor / p.fem_tolerance, 2) << " | " << st << " | " << num(p.kappa, 3)
     << " | " << num(p.n_opt, 4) << " | "
     << (p.explicit_ran ? std::to_string(p.explicit_steps) : p.explicit_note) << " | "
     << num(ratio, 3) << " |\n";
}

}  // namespace

int study_solver(const std::string& dir, bool quick, std::ostream& out) {
  std::string cache;
  try {
    cache = default_fem_cache_dir();
  } catch (const InputError&) {
    cache.clear();
  }
  const std::vector<double> lh = quick ? std::vector<double>{2, 6, 24}
                                       : std::vector<double>{2, 4, 6, 12, 24, 50, 100, 200};
  const double budget = quick ? 5e7 : 5e9;  // bond-steps: ~0.5 s and ~45 s at 1.1e8 per second
  json j;
  j["study"] = "solver";
  j["scene"] = "fixed beam, h = 1 m, 10 rows (mesh 2, lambda 0.715), L/h swept; FEM Q3";
  j["explicit_budget_bond_steps"] = budget;
  std::ostringstream csv, md;
  csv << "slenderness,particles,bonds,dem_backward_error,dem_refinement_change,dem_condition,"
         "dem_floor,fem_level,fem_dofs,fem_backward_error,fem_refinement_change,fem_condition,"
         "fem_floor,fem_tolerance,fem_uy_status,kappa_minv_k,n_opt,explicit_steps,"
         "steps_over_n_opt,explicit_note,refused\n";
  md << "### Solver limits\n\nThe fixed beam (h = 1 m, 10 rows, mesh 2, lambda 0.715; FEM Q3) "
        "against L/h. Static solves: the normwise backward error eta = |f - K x| / (|K| |x| + "
        "|f|) after one refinement step, the change that step made (the first solve's forward "
        "error, to first order), the condition estimate and its round-off floor cond(K) eps "
        "(a value's change below it is noise). Explicit: steps to 1e-6 at the optimal damping "
        "and 0.99 dt_crit against kappa(M^-1 K), beside the heavy-ball prediction N_opt.\n\n"
        "| L/h | particles | DEM eta | DEM change | DEM cond | FEM level (DOFs) | FEM eta | "
        "FEM change | FEM cond | FEM floor / tol | u_y FEM status | kappa | N_opt | steps | "
        "steps / N_opt |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  SvgPlot pa, pb;
  pa.title = "static solves: round-off floor cond(K) eps against L/h";
  pa.xlabel = "L/h";
  pa.ylabel = "relative";
  pb.title = "explicit steps to 1e-6 against kappa(M^-1 K)";
  pb.xlabel = "kappa";
  pb.ylabel = "steps";
  SvgSeries dfl, ffl, dch, steps, pred;
  dfl.label = "DEM cond eps";
  ffl.label = "FEM cond eps";
  dch.label = "DEM refinement change";
  steps.label = "explicit steps";
  pred.label = "N_opt";
  pred.dashed = true;
  for (double x : lh) {
    const SolverLimitPoint p = solver_limit_point(x, budget, cache);
    solver_row(x, p, j, csv, md);
    if (std::isfinite(p.dem_floor)) dfl.x.push_back(x), dfl.y.push_back(p.dem_floor);
    if (std::isfinite(p.fem_floor)) ffl.x.push_back(x), ffl.y.push_back(p.fem_floor);
    if (p.dem_refinement_change > 0) dch.x.push_back(x), dch.y.push_back(p.dem_refinement_change);
    if (std::isfinite(p.kappa)) pred.x.push_back(p.kappa), pred.y.push_back(p.n_opt);
    if (p.explicit_ran) steps.x.push_back(p.kappa), steps.y.push_back(p.explicit_steps);
  }
  if (!quick) {
    md << "\nA refused point says why (the solve's own check: the DEM and the FEM refuse a "
          "backward error above 1e-10). Explicit runs beyond the budget are predictions only.\n";
  }
  pa.series = {dfl, ffl, dch};
  pb.series = {steps, pred};
  write_study(dir, "solver", j, csv.str(), svg_plots({pa, pb}), md.str(), out);
  out << md.str();
  return 0;
}

}  // namespace bbm::compare::failure

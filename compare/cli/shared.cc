#include "compare/cli/shared.h"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "compare/report/case_report.h"
#include "compare/requirements.h"
#include "dem/explicit.h"

namespace bbm::compare::cli {

// A case's JSON as it will read once its files are in place: paths into the staging folder
// become paths into the output folder.
nlohmann::json in_place(nlohmann::json j, const OutputFolder& folder) {
  if (j.is_string()) return folder.final_paths(j.get<std::string>());
  if (j.is_structured())
    for (auto& v : j) v = in_place(v, folder);
  return j;
}

void check_finite(const Scene& s, const std::map<std::string, double>& m) {
  for (const auto& [k, v] : m)
    if (!std::isfinite(v))
      throw SolverError(s.name + ": metric " + k + " is not finite; nothing was written");
}

std::string fixed(double v, int prec) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

std::string sci(double v, int prec) {
  std::ostringstream o;
  o << std::scientific << std::setprecision(prec) << v;
  return o.str();
}

std::string gate_failure(const CaseComparison& c, const GateResult& g) {
  std::ostringstream m;
  m << c.scene.name << ": gate " << g.gate.metric << " (" << g.gate.on << ") = " << g.value
    << " outside [" << g.gate.min << ", " << g.gate.max << "]";
  return m.str();
}

// Why the FEM study stopped short of fem.tolerance, for the one-line summaries.
std::string tolerance_note(const fem::Study& st) {
  if (st.reached_tolerance) return "";
  if (st.stop_reason == "solver") return " (fem.tolerance not reached: " + st.failure + ")";
  return st.budget_reached ? " (fem.tolerance not reached: stopped by the budget, fem.max_dofs "
                             "or max_memory_mib)"
                           : " (fem.tolerance not reached by fem.refinements)";
}

// A required FEM value not certified, or a gate that cannot be judged, fails the run (exit 1).
void add_unconverged(const CaseComparison& c, std::vector<std::string>& failures) {
  for (const auto& line : required_failures(c)) failures.push_back(line);
}

// One warning per deprecated key the scene still uses.
void warn_deprecated(const Scene& s) {
  for (const std::string& d : s.deprecations) std::cerr << "bbm: warning: " << s.file << ": " << d << "\n";
}

namespace {
// A gate's bound, with the digits that tell min from max (0.9998 is not "1.000").
std::string bound(double v) {
  std::ostringstream o;
  o << std::setprecision(8) << v;
  return o.str();
}
}  // namespace

// A failed DEM run is written into the reports first, then fails the command (exit 3): one
// line, the first failure, and how many more there were.
void throw_solver_failures(const std::vector<std::string>& f) {
  if (f.empty()) return;
  throw SolverError(f.front() + (f.size() > 1 ? " (and " + std::to_string(f.size() - 1) +
                                                    " more failed DEM run(s), see report.md)"
                                              : ""));
}

// Where the DEM is out of its depth: one line each on stderr (the report carries them too).
void warn(const CaseComparison& c) {
  for (const std::string& w : c.warnings)
    std::cerr << "bbm: warning: " << c.scene.name << ": " << w << "\n";
}

// The failure of a case, for report.md.
std::string failure_md(const CaseComparison& c) {
  return c.dem.failed() ? "**DEM run failed** (exit 3): " + c.dem.failure + "\n\n" : "";
}

void print_case(const CaseComparison& c, std::ostream& out) {
  const auto& r = c.dem.result;
  out << c.scene.name << ": ";
  if (c.ran_dem)
    out << "DEM " << packing_name(c.scene.dem.packing) << " spacing " << c.scene.dem.spacing
        << " m, lambda " << c.lambda << ", " << r.particles << " particles, "
        << fixed(r.wall_s * 1e3, 1) << " ms";
  else
    out << "DEM not run (--only fem; the FEM is asked at its " << c.dem.model.particles.size()
        << " particles)";
  if (c.has_fem)
    out << " | FEM Q" << c.scene.fem.degree << ", " << c.fem.finest.dofs << " DOFs ("
        << c.fem.levels.size() << " levels, " << c.fem.finest.solver
        << (c.fem.finest.ranks > 1 ? ", " + std::to_string(c.fem.finest.ranks) + " ranks" : "")
        << "), " << fixed(c.fem.wall_s * 1e3, 1) << " ms"
        << (c.fem.cached_levels > 0
                ? " (" + std::to_string(c.fem.cached_levels) + " of " +
                      std::to_string(c.fem.levels.size()) + " levels from the FEM cache)"
                : std::string())
        << tolerance_note(c.fem);
  out << "\n";
  if (!c.fem_degree_choice.empty()) out << "  " << c.fem_degree_choice << "\n";
  if (c.dem.explicit_details) {
    const auto& e = *c.dem.explicit_details;
    out << "  explicit " << dem::integrator_name(e.scheme) << ": " << e.stats.steps << " of "
        << c.scene.dem.max_steps << " steps, " << dem::outcome_name(e.stats.outcome)
        << " (optimal_steps " << std::lround(e.optimal_steps) << "), dt = " << sci(e.dt, 3)
        << " s, dt_crit = " << sci(e.dt_crit, 3) << " s (dt/dt_crit " << fixed(e.dt / e.dt_crit, 3)
        << "), alpha = " << sci(e.damping.alpha, 3) << " 1/s, beta = " << sci(e.damping.beta, 3)
        << " s, residual " << sci(e.stats.residual, 2) << ", " << fixed(e.stats.wall_s * 1e3, 1)
        << " ms + " << fixed(e.setup_s * 1e3, 1) << " ms set-up ("
        << fixed(e.spectrum.wall_s * 1e3, 1) << " ms spectrum, omega_min by "
        << e.spectrum.omega_min_method << ")\n";
  }
  if (c.dem.failed()) out << "  DEM RUN FAILED: " << c.dem.failure << "\n";
  out << table3_text(c);
  for (const auto& g : c.gates)
    out << "  gate " << g.gate.metric << " (" << g.gate.on << ", "
        << (g.gate.kind == GateKind::derived ? "derived" : "regression band") << ") "
        << (g.unjudged ? "CANNOT BE JUDGED: " + g.note
            : g.skipped ? "skipped: " + g.note
                      : fixed(g.value, 6) + " in [" + bound(g.gate.min) + ", " +
                            bound(g.gate.max) + "] " + (g.pass ? "pass" : "FAIL"))
        << "\n";
}


}  // namespace bbm::compare::cli

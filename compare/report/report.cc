#include "compare/report/report.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <unistd.h>

#include "cases/analytic.h"
#include "cases/files.h"
#include "fem_reference/stack.h"
#include "compare/compare.h"

namespace bbm::compare {

namespace fs = std::filesystem;

namespace {
// Probe by creating a file, not by permission bits: root, ACLs and read-only mounts all decide
// differently, and the user should hear before the solve, not after it. Returns the reason a
// file cannot be created in `dir`, or an empty string.
std::string cannot_create_in(const std::string& dir) {
  std::string probe = (fs::path(dir) / ".bbm_probe_XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  std::remove(probe.c_str());
  return "";
}
}  // namespace

void ensure_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("--out", dir, "cannot create the output folder (" + ec.message() + ")");
  if (const std::string why = cannot_create_in(dir); !why.empty())
    throw InputError("--out", dir, "the output folder is not writable (" + why + ")");
}

void ensure_writable_file(const std::string& option, const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(option, path, "is a folder, not a file");
  const fs::path parent = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : ".";
  if (!fs::is_directory(parent, ec))
    throw InputError(option, path, "its folder " + parent.string() + " does not exist");
  if (const std::string why = cannot_create_in(parent.string()); !why.empty())
    throw InputError(option, path, "its folder is not writable (" + why + ")");
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_atomically(path, [&](std::ostream& o) { o << content; });
}

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

namespace {
nlohmann::json metrics_json(const std::map<std::string, double>& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : m) j[k] = finite_or_null(v);
  return j;
}

// An explicit run's step, damping, spectrum, outcome and residual history (DESIGN.md).
nlohmann::json explicit_json(const Scene& s, const dem::ExplicitRun& e) {
  nlohmann::json hist = nlohmann::json::array();
  // At most ~200 points of the residual history, always with the last one.
  const size_t n = e.stats.history.size(), stride = std::max<size_t>(1, n / 200);
  for (size_t k = 0; k < n; k += stride)
    hist.push_back({e.stats.history[k].first, finite_or_null(e.stats.history[k].second)});
  if (n && (n - 1) % stride)
    hist.push_back({e.stats.history.back().first, finite_or_null(e.stats.history.back().second)});
  return {
      {"integrator", dem::integrator_name(e.scheme)},
      {"dt_s", e.dt},
      {"dt_crit_s", e.dt_crit},
      {"dt_factor", s.dem.dt_factor},
      {"dt_over_dt_crit", e.dt / e.dt_crit},
      {"steps", e.stats.steps},
      {"max_steps", s.dem.max_steps},
      {"converged", e.stats.converged},
      {"outcome", dem::outcome_name(e.stats.outcome)},
      {"residual", finite_or_null(e.stats.residual)},
      {"residual_tol", s.dem.residual_tol},
      {"optimal_steps", e.optimal_steps},
      {"predicted_radius", e.predicted_radius},
      {"translation_error_bound_m", finite_or_null(e.translation_error)},
      {"omega_min", e.spectrum.omega_min},
      {"omega_max", e.spectrum.omega_max},
      {"omega_max_method", e.spectrum.omega_max_method},
      {"omega_min_method", e.spectrum.omega_min_method},
      {"omega_min_upper", e.spectrum.omega_min_upper},
      {"omega_min_error", e.spectrum.omega_min_error},
      {"omega_min_iterations", e.spectrum.omega_min_iterations},
      {"omega_min_wall_s", e.spectrum.omega_min_s},
      {"alpha", e.damping.alpha},
      {"beta", e.damping.beta},
      {"spectrum_wall_s", e.spectrum.wall_s},
      {"setup_wall_s", e.setup_s},
      {"integrate_wall_s", e.stats.wall_s},
      {"residual_history", hist}};
}

}  // namespace

nlohmann::json dem_result_json(const Scene& s, double lambda, const dem::DemRun& run) {
  const dem::Result& r = run.result;
  nlohmann::json j;
  j["case"] = s.name;
  j["scene"] = s.file;
  j["dem"] = {{"metrics", metrics_json(r.metrics)},
              {"wall_s", r.wall_s},
              {"particles", r.particles},
              {"bonds", r.bond_count},
              {"dofs", 3 * r.particles},
              {"packing", packing_name(s.dem.packing)},
              {"spacing", s.dem.spacing},
              {"lambda", lambda},
              {"calibration", calibration_name(s.dem.calibration)},
              {"bond_young", s.dem.bond_young.value_or(s.material.young)},
              {"calibration_note", s.dem.calibration_note},
              {"solver", dem_solver_name(s.dem.solver)},
              {"status", run.failed() ? "failed" : "ok"},
              {"displacement_verdict", verdict_json(run.displacement)},
              {"force_verdict", verdict_json(run.force)}};
  if (run.failed()) j["dem"]["failure"] = run.failure;
  // The force verdict's error_estimate is one number for all force and stress metrics, and
  // what it measures depends on the solve: say which, so nobody reads J^1/2 as a fraction.
  // Each metric's own bar, in its own unit, is with the metric.
  if (run.force.gateable()) {
    const bool energy = std::isfinite(run.energy_error);
    j["dem"]["force_verdict"]["error_estimate_is"] =
        energy ? "energy-norm error ||u - u*||_K in J^1/2, from which each metric's bar is derived"
               : "relative to each force and stress value";
    if (energy) j["dem"]["energy_norm_error_J05"] = run.energy_error;
  }
  if (s.dem.solver == DemSolver::static_solve) {
    // The solve that ran ("auto" resolves by size, dem/static_amg.h) and, for "auto", the ask.
    j["dem"]["static_solver"] = dem_static_solver_name(run.model.static_solver);
    if (s.dem.static_solver == DemStaticSolver::automatic) j["dem"]["static_solver_asked"] = "auto";
  }
  if (std::isfinite(run.backward_error)) j["dem"]["backward_error"] = run.backward_error;
  if (run.explicit_details) j["dem"]["explicit"] = explicit_json(s, *run.explicit_details);
  if (!run.files.empty()) j["dem"]["vtk"] = run.files;
  const auto analytic = analytic_metrics(s);
  if (!analytic.empty()) {
    j["analytic"] = metrics_json(analytic);
    j["analytic_assumptions"] = analytic_assumptions(s);
  }
  return j;
}

fem::Study run_fem_study(const Scene& s, const std::string& vtu_path) {
  fem::SolveOptions o;
  o.degree = s.fem.degree;
  o.plane_strain = s.fem.plane_strain;
  o.adaptive = s.fem.adaptive;
  o.direct_solver = s.fem.solver;
  o.vtu_path = vtu_path;
  // Default: the scene's compared metric names that the global questions answer (the FEM alone
  // asks them of the whole field: uy_max_mm is the largest |u_y| anywhere).
  std::vector<std::string> on = s.fem.converge_on;
  if (on.empty())
    for (const std::string& k : scene_metrics(s)) {
      const auto& names = fem::standard_metric_names();
      if (std::find(names.begin(), names.end(), k) != names.end()) on.push_back(k);
    }
  const std::set<std::string> stop(on.begin(), on.end());
  return fem::stack::converge(
      s, o, [&](const fem::Sampler& smp) { return fem::standard_answers(s, smp); }, stop,
      s.fem.first_level);
}

nlohmann::json verdict_json(const Verdict& v) {
  nlohmann::json j = {{"status", status_name(v.status)},
                      {"error_estimate", v.gateable() ? finite_or_null(v.error_estimate)
                                                      : nlohmann::json(nullptr)},
                      {"reason", v.reason},
                      {"observed_exponent", finite_or_null(v.observed_exponent)},
                      {"expected_exponent", finite_or_null(v.expected_exponent)}};
  if (v.location.known()) {
    j["location"] = {{"x", v.location.x}, {"y", v.location.y}};
    if (v.location.particle >= 0) j["location"]["particle"] = v.location.particle;
  } else {
    j["location"] = nullptr;
  }
  return j;
}

nlohmann::json fem_study_json(const Scene& s, const fem::Study& st) {
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& [k, m] : st.metrics) {
    // Questions that compare with a DEM (field errors, the FEM at the DEM extremes' places) are
    // reported with the comparison, not as the FEM's own answers.
    if (k.rfind("cmp_", 0) == 0 || k.rfind("fem_at_dem_", 0) == 0) continue;
    nlohmann::json e = verdict_json(m.verdict);
    e["value"] = finite_or_null(m.value);
    e["kind"] = fem::kind_name(m.kind);
    e["extrapolated"] = finite_or_null(m.extrapolated);
    e["bound"] = finite_or_null(m.bound);
    e["order"] = finite_or_null(m.order);
    e["admissible_orders"] = {finite_or_null(m.admissible[0]), finite_or_null(m.admissible[1])};
    e["singular"] = m.verdict.status == Status::singular;
    e["exact"] = m.verdict.status == Status::exact;
    e["gated_stop"] = st.gated.count(k) > 0;
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : m.rows) {
      nlohmann::json row = {{"level", r.level},
                            {"dofs", r.dofs},
                            {"h", finite_or_null(r.h)},
                            {"value", finite_or_null(r.value)},
                            {"change", finite_or_null(r.change)},
                            {"order", finite_or_null(r.order)}};
      if (r.where.known()) row["location"] = {{"x", r.where.x}, {"y", r.where.y}};
      rows.push_back(row);
    }
    e["table"] = rows;
    metrics[k] = e;
  }
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : st.levels)
    levels.push_back({{"level", l.level},
                      {"dofs", l.dofs},
                      {"cells", l.cells},
                      {"wall_s", l.wall_s},
                      {"kelly_estimate", l.kelly_estimate},
                      {"iterations", l.iterations},
                      {"solver", l.solver},
                      {"backward_error", finite_or_null(l.backward_error)},
                      {"refinement_change", finite_or_null(l.refinement_change)},
                      {"condition_estimate", finite_or_null(l.condition_estimate)}});
  nlohmann::json corners = nlohmann::json::array();
  for (const auto& c : st.corners)
    corners.push_back({{"x", c.x}, {"y", c.y}, {"kind", "clamped-free"},
                       {"lambda", finite_or_null(c.lambda)},  // null: unknown (orthotropic)
                       {"stress_exponent", finite_or_null(c.lambda - 1.0)}});
  return {{"metrics", metrics},
          {"dofs", st.finest.dofs},
          {"cells", st.finest.cells},
          {"degree", s.fem.degree},
          {"plane", s.fem.plane_strain ? "strain" : "stress"},
          {"solver", st.finest.solver},
          {"ranks", st.finest.ranks},
          {"wall_s", st.wall_s},
          {"reached_tolerance", st.reached_tolerance},
          {"budget_reached", st.budget_reached},
          {"stop_reason", st.stop_reason},
          {"failure", st.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(st.failure)},
          {"singular_corners", corners},
          {"max_dofs", s.fem.max_dofs},
          {"memory_max_dofs", s.fem.memory_max_dofs},
          {"tolerance", s.fem.tolerance},
          {"levels", levels}};
}

nlohmann::json calibration_json(const Scene& s, const dem::Calibration& c) {
  nlohmann::json j;
  j["case"] = s.name;
  j["packing"] = packing_name(s.dem.packing);
  j["spacing"] = s.dem.spacing;
  j["particles"] = c.particles;
  j["bonds"] = c.bonds;
  j["d_a_mm"] = c.d_a_mm;
  j["lambdas"] = c.lambdas;
  j["dy_mm"] = c.dy_mm;
  j["ratios"] = c.ratios;
  j["fit"] = {{"a", c.fit.a}, {"b", c.fit.b}, {"r2", c.fit.r2}, {"space", "log"}};
  j["lambda_star_fit"] = c.lambda_star_fit;
  j["lambda_star_root"] = c.lambda_star_root;
  j["root_solves"] = c.root_solves;
  j["wall_s"] = c.wall_s;
  if (s.paper) {
    const PaperReference& p = *s.paper;
    nlohmann::json pj;
    pj["source"] = p.source;
    pj["lambdas"] = p.lambdas;
    pj["dy_mm"] = p.dy_mm;
    if (p.fit_a) pj["fit"] = {{"a", *p.fit_a}, {"b", p.fit_b.value_or(0)},
                              {"r2", p.fit_r2.value_or(0)}};
    if (p.lambda_star) pj["lambda_star"] = *p.lambda_star;
    j["paper"] = pj;
    const CalibrationCheck chk = check_calibration(s, c);
    if (chk.checked)
      j["check"] = {{"tolerance", p.tolerance}, {"worst_rel", chk.worst_rel}, {"pass", chk.pass}};
  }
  return j;
}

namespace {
// Our d_y at the paper's lambda, when that lambda was solved.
const double* ours_at(const dem::Calibration& c, double lam) {
  for (size_t k = 0; k < c.lambdas.size(); ++k)
    if (std::abs(c.lambdas[k] - lam) < 1e-12) return &c.dy_mm[k];
  return nullptr;
}
std::string f(double v, int prec) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}
}  // namespace

CalibrationCheck check_calibration(const Scene& s, const dem::Calibration& c) {
  CalibrationCheck chk;
  if (!s.paper || s.paper->tolerance <= 0 || s.paper->dy_mm.empty()) return chk;
  chk.checked = true;
  const PaperReference& p = *s.paper;
  for (size_t k = 0; k < p.lambdas.size(); ++k) {
    const double* ours = ours_at(c, p.lambdas[k]);
    if (!ours) {
      chk.pass = false;
      chk.worst_rel = INFINITY;
      continue;
    }
    const double rel = std::abs(*ours - p.dy_mm[k]) / p.dy_mm[k];
    chk.worst_rel = std::max(chk.worst_rel, rel);
    if (!(rel <= p.tolerance)) chk.pass = false;
  }
  return chk;
}

std::string calibration_table_md(const Scene& s, const dem::Calibration& c) {
  std::ostringstream o;
  o << "| lambda | d_y ours [mm] | d_y paper [mm] | d_y/d_y,a ours [%] | d_y/d_y,a paper [%] | "
       "difference |\n|---|---|---|---|---|---|\n";
  for (size_t k = 0; k < c.lambdas.size(); ++k) {
    o << "| " << f(c.lambdas[k], 2) << " | " << f(c.dy_mm[k], 4) << " | ";
    double paper = NAN;
    if (s.paper)
      for (size_t q = 0; q < s.paper->lambdas.size(); ++q)
        if (std::abs(s.paper->lambdas[q] - c.lambdas[k]) < 1e-12) paper = s.paper->dy_mm[q];
    if (std::isfinite(paper))
      o << f(paper, 3) << " | " << f(100 * c.ratios[k], 2) << " | "
        << f(100 * paper / c.d_a_mm, 1) << " | " << f(100 * (c.dy_mm[k] / paper - 1), 2)
        << " % |\n";
    else
      o << "- | " << f(100 * c.ratios[k], 2) << " | - | - |\n";
  }
  o << "\n| fit (eq. 12, log space) | a | b | R^2 | lambda* = a^(-1/b) | lambda* (root find) |\n"
       "|---|---|---|---|---|---|\n";
  o << "| ours | " << f(c.fit.a, 4) << " | " << f(c.fit.b, 3) << " | " << f(c.fit.r2, 4) << " | "
    << f(c.lambda_star_fit, 4) << " | " << f(c.lambda_star_root, 4) << " |\n";
  if (s.paper && s.paper->fit_a)
    o << "| paper | " << f(*s.paper->fit_a, 4) << " | " << f(s.paper->fit_b.value_or(NAN), 3)
      << " | " << f(s.paper->fit_r2.value_or(NAN), 4) << " | "
      << f(s.paper->lambda_star.value_or(NAN), 4) << " | - |\n";
  return o.str();
}

std::string calibration_table_text(const Scene& s, const dem::Calibration& c) {
  std::ostringstream o;
  o << "  lambda   d_y ours   d_y paper   ratio ours   diff\n";
  for (size_t k = 0; k < c.lambdas.size(); ++k) {
    double paper = NAN;
    if (s.paper)
      for (size_t q = 0; q < s.paper->lambdas.size(); ++q)
        if (std::abs(s.paper->lambdas[q] - c.lambdas[k]) < 1e-12) paper = s.paper->dy_mm[q];
    o << "  " << std::setw(6) << f(c.lambdas[k], 2) << "   " << std::setw(8)
      << f(c.dy_mm[k], 4) << "   " << std::setw(9)
      << (std::isfinite(paper) ? f(paper, 3) : std::string("-")) << "   " << std::setw(9)
      << f(100 * c.ratios[k], 2) << "%   "
      << (std::isfinite(paper) ? f(100 * (c.dy_mm[k] / paper - 1), 2) + "%" : std::string("-"))
      << "\n";
  }
  o << "  fit d/d_a = a lambda^b: a = " << f(c.fit.a, 4) << ", b = " << f(c.fit.b, 3)
    << ", R^2 = " << f(c.fit.r2, 4) << ", lambda* = " << f(c.lambda_star_fit, 4)
    << " (root find: " << f(c.lambda_star_root, 4) << ")";
  if (s.paper && s.paper->fit_a)
    o << "\n  paper:                 a = " << f(*s.paper->fit_a, 4)
      << ", b = " << f(s.paper->fit_b.value_or(NAN), 3)
      << ", R^2 = " << f(s.paper->fit_r2.value_or(NAN), 4)
      << ", lambda* = " << f(s.paper->lambda_star.value_or(NAN), 4);
  o << "\n";
  return o.str();
}

}  // namespace bbm::compare

#include "compare/commands.h"
#include "compare/requirements.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <iomanip>
#include <ostream>
#include <memory>
#include <sstream>
#include <unistd.h>

#include "cases/analytic.h"
#include "compare/compare.h"
#include "compare/family.h"
#include "compare/output_folder.h"
#include "compare/paths.h"
#include "compare/report.h"
#include "fem_reference/stack.h"
#include "compare/transfer.h"
#include "dem/blocks.h"
#include "dem/calibrate.h"
#include "dem/homogenise.h"
#include "dem/model.h"
#include "dem/policy.h"
#include "dem/run.h"

namespace bbm::compare {

namespace fs = std::filesystem;

std::vector<double> parse_lambda_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v) || !(v > 0.0) || v > 2.0)
      throw InputError("command line", "--lambdas",
                       "\"" + item + "\" is not a number in (0, 2]");
    out.push_back(v);
  }
  if (out.size() < 2) throw InputError("command line", "--lambdas", "give two or more values");
  return out;
}

std::string fem_cache_dir_of(bool on, const std::string& dir) {
  if (!on) return "";
  return dir.empty() ? default_fem_cache_dir() : dir;
}

namespace {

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

}  // namespace

namespace {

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

// A gate's bound, with the digits that tell min from max (0.9998 is not "1.000").
std::string bound(double v) {
  std::ostringstream o;
  o << std::setprecision(8) << v;
  return o.str();
}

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

}  // namespace

namespace {

// Explicit progress for a person at a terminal (never in a log or a pipe): the step, the residual
// against its target, the rate and an ETA from how fast the residual fell since the last line.
std::function<void(long, double)> progress_line(const Scene& s) {
  if (!::isatty(STDERR_FILENO)) return nullptr;
  struct State {
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now(), last = t0;
    long step = 0;
    double res = 0;
  };
  auto st = std::make_shared<State>();
  const double target = s.dem.residual_tol;
  return [st, target](long step, double res) {
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - st->last).count();
    if (since < 1.0) return;
    const double rate = (step - st->step) / since;
    std::string eta = "ETA unknown";
    if (st->res > 0 && res > 0 && res < st->res && step > st->step) {
      const double per_step = std::log(res / st->res) / (step - st->step);  // < 0
      const double left = std::log(target / res) / per_step;
      eta = "ETA " + fixed(std::max(0.0, left) / std::max(rate, 1e-9), 1) + " s";
    }
    std::cerr << "  explicit: step " << step << ", residual " << sci(res, 2) << " (target "
              << sci(target, 1) << "), " << static_cast<long>(rate) << " steps/s, " << eta
              << "\n";
    st->last = now;
    st->step = step;
    st->res = res;
  };
}

// The report of one run: a section per case (per lambda), the FEM-only layout for --only fem.
std::string run_report(const Scene& s, const std::vector<CaseComparison>& done) {
  std::ostringstream md;
  md << "# " << s.name << "\n\n" << s.description << "\n\n";
  for (const auto& c : done) {
    if (c.ran_dem)
      md << "## lambda " << c.lambda << (c.lambda == s.dem.lambda() ? " (gated)" : "") << "\n\n";
    else
      md << "## FEM reference (--only fem: the DEM was not run; the FEM is asked at its "
         << c.dem.model.particles.size() << " particles, as in a combined run)\n\n";
    if (c.has_fem)
      md << "FEM Q" << c.scene.fem.degree << ", " << c.fem.finest.dofs << " DOFs, "
         << c.fem.levels.size() << " levels" << tolerance_note(c.fem) << ".\n\n"
         << (c.fem_degree_choice.empty() ? "" : c.fem_degree_choice + ".\n\n");
    else
      md << "FEM not run" << (s.compare.run_fem ? " (--only dem)" : " (compare.run_fem = false)")
         << ".\n\n";
    md << failure_md(c) << (c.ran_dem ? body_md(c) + "\n" : "") << table3_md(c) << "\n"
       << extremes_md(c) << "\n" << uncertified_md(c) << reading_md(c) << "\n";
  }
  if (!s.bearings.empty() || !s.patches.empty())
    md << "Load introduction: the FEM stress at the ends of the bearing plates and loading "
          "plates (and at point supports) is singular; its field extremes there are flagged, "
          "never gated, and particles near them are left out of the field errors.\n\n";
  std::vector<const CaseComparison*> ptrs;
  for (const auto& c : done) ptrs.push_back(&c);
  if (!ptrs.empty() && !s.gates.empty()) md << "## Gates\n\n" << gates_md(ptrs);
  return md.str();
}

}  // namespace

int cmd_run(const RunOptions& o, std::ostream& out) {
  Scene s = load_scene(o.scene, o.sets);
  dem::resolve_calibration(s, calibration_cache_dir());  // the policy, before any solve
  scene_metrics(s);  // names in compare.metrics, .require, .allow_unconverged, before any solve
  if (fem::stack::rank() == 0) warn_deprecated(s);
  const bool root = fem::stack::rank() == 0;  // under mpirun only rank 0 talks and writes
  const bool quiet = o.quiet || !root;
  const std::string target = o.out_dir.empty() ? default_run_dir(s.name) : o.out_dir;
  if (o.frame_every > 0 && (!o.dem || s.dem.solver == DemSolver::static_solve) && root)
    std::cerr << "bbm: note: --frame-every is ignored: "
              << (o.dem ? "dem.solver = \"static\" has no time steps (frames need "
                          "--set dem.solver=explicit)"
                        : "--only fem runs no DEM")
              << "\n";
  if (o.frame_every > 0 && o.dem && s.dem.solver == DemSolver::explicit_dynamics) {
    // The frame budget, before anything is written.
    const dem::FrameEstimate e = dem::estimate_frames(s, s.dem.lambda(), o.frame_every);
    const double gib = 1024.0 * 1024.0 * 1024.0;
    const double per_lambda = static_cast<double>(s.dem.lambdas.size());
    if (e.frames * per_lambda > static_cast<double>(o.max_frames) ||
        e.bytes * per_lambda > gib)
      throw InputError("--frame-every", std::to_string(o.frame_every),
                       "would write about " + std::to_string(std::lround(e.frames * per_lambda)) +
                           " frames (about " + fixed(e.bytes * per_lambda / (1024.0 * 1024.0), 0) +
                           " MiB) for about " + std::to_string(std::lround(e.steps)) + " steps" +
                           (per_lambda > 1 ? " per lambda, " + std::to_string(s.dem.lambdas.size()) +
                                                 " lambdas"
                                           : std::string()) +
                           "; the budget is " + std::to_string(o.max_frames) +
                           " frames (--max-frames) and 1 GiB: raise --frame-every");
  }
  if (!o.json.empty() && root) ensure_writable_file("--json", o.json);
  // Written whole into a staging folder, moved in at the end (compare/output_folder.h).
  OutputFolder folder(target, "--out", root, [&](const std::string& m) {
    if (!quiet) std::cerr << "bbm: note: " << m << "\n";
  });
  const std::string& dir = folder.dir();
  nlohmann::json all = nlohmann::json::array();
  std::string csv = csv_header();
  std::vector<std::string> failures, solver_failures;
  std::vector<CaseComparison> done;
  // Every lambda of a series against one FEM study (it does not depend on lambda); the gated
  // (first) lambda's files are dem_<case>.vtp as in verify, the others dem_<case>_lambda<l>.
  const std::vector<double> lambdas = o.dem ? s.dem.lambdas : std::vector<double>{s.dem.lambda()};
  for (double lam : lambdas) {
    CompareOptions co;
    co.run_fem = o.fem;
    co.run_dem = o.dem;
    co.dem.threads = o.threads;
    co.dem.frame_every = o.frame_every;
    co.out_dir = dir;
    co.fem_cache_dir = fem_cache_dir_of(o.fem_cache, o.fem_cache_dir);
    co.dem.vtk_prefix = "dem_" + s.name + (lam == s.dem.lambda() ? "" : "_lambda" + fixed(lam, 3));
    if (!root) co.dem.vtk_prefix.clear();
    if (!done.empty() && done.front().has_fem) co.fem_study = &done.front().fem;
    if (!quiet) co.dem.progress = progress_line(s);
    CaseComparison c = compare_case(s, lam, co);
    check_finite(s, c.dem_metrics);
    if (root && !quiet) warn(c);  // --quiet: errors and failures only
    all.push_back(in_place(case_json(c), folder));
    csv += csv_rows(c);
    if (!quiet) print_case(c, out);
    for (const auto& g : c.gates)
      if (!g.skipped && !g.pass) failures.push_back(gate_failure(c, g));
    if (lam == s.dem.lambda()) add_unconverged(c, failures);
    if (c.dem.failed()) solver_failures.push_back(c.dem.failure);
    done.push_back(std::move(c));
  }
  if (!root) {
    if (!solver_failures.empty()) throw SolverError(solver_failures.front());
    return failures.empty() ? 0 : 1;
  }
  const std::string dump = all.dump(2) + "\n";
  write_file_atomic((fs::path(dir) / "results.csv").string(), csv);
  write_file_atomic((fs::path(dir) / "report.md").string(), folder.final_paths(run_report(s, done)));
  write_file_atomic((fs::path(dir) / "results.json").string(), dump);  // the manifest
  folder.commit();
  if (!o.json.empty()) write_file_atomic(o.json, dump);
  if (!quiet) out << "bbm: report in " << (fs::path(folder.target()) / "report.md").string() << "\n";
  for (const auto& f : failures) std::cerr << "bbm: FAIL " << f << "\n";
  throw_solver_failures(solver_failures);
  return failures.empty() ? 0 : 1;
}

namespace {


// bbm calibrate --lattice: every policy's parameters for the scene's packing and spacing, the
// homogenised lattice's E_x, nu_xy, G beside the same measured on a block of 40 x 40 spacings.
int calibrate_lattice(const Scene& loaded, const CalibrateOptions& o, std::ostream& out) {
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream txt;
  const double E = loaded.material.young;
  txt << loaded.name << ": " << packing_name(loaded.dem.packing) << ", spacing "
      << loaded.dem.spacing << " m, E = " << E * 1e-9 << " GPa, nu = " << loaded.material.poisson
      << "\n"
      << "  policy   lambda  E_bond/E | lattice (closed form): E_x/E   nu_xy    G/E | block "
         "40 x 40: E_x/E   nu_xy    G/E | parameters\n";
  for (CalibrationPolicy pol : {CalibrationPolicy::paper, CalibrationPolicy::column, CalibrationPolicy::lattice,
                          CalibrationPolicy::section}) {
    Scene s = loaded;
    s.dem.calibration = pol;
    s.dem.resolved = false;
    s.dem.edge_delta = {NAN, NAN};
    s.dem.clamp_holds_rotation = true;
    s.dem.wall_anchors = false;
    if (pol != CalibrationPolicy::paper) s.dem.bond_young.reset();
    if (pol == CalibrationPolicy::paper && (loaded.dem.calibration != CalibrationPolicy::paper))
      s.dem.lambdas = {dem::table2_lambda(s.dem.packing)};
    dem::resolve_calibration(s, calibration_cache_dir());
    const double lam = s.dem.lambda(), Eb = s.dem.bond_young.value_or(E);
    const dem::LatticeConstants c = dem::scene_lattice(s, lam, Eb);
    const dem::BlockTest b = dem::block_test(s, 40);
    txt << "  " << std::left << std::setw(8) << calibration_name(pol) << std::right << " "
        << fixed(lam, 4) << " " << std::setw(9) << fixed(Eb / E, 4) << " | " << std::setw(28)
        << fixed(c.Ex() / E, 4) << " " << std::setw(7) << fixed(c.nu_xy(), 4) << " "
        << std::setw(6) << fixed(c.G() / E, 4) << " | " << std::setw(19)
        << fixed(b.measured.Ex() / E, 4) << " " << std::setw(7) << fixed(b.measured.nu_xy(), 4)
        << " " << std::setw(6) << fixed(b.measured.G() / E, 4) << " | " << s.dem.calibration_note
        << "\n";
    rows.push_back({{"policy", calibration_name(pol)},
                    {"lambda", lam},
                    {"bond_young", Eb},
                    {"edge_delta", {finite_or_null(s.dem.edge_delta[0]),
                                    finite_or_null(s.dem.edge_delta[1])}},
                    {"lattice", {{"Ex", c.Ex()}, {"Ey", c.Ey()}, {"nu_xy", c.nu_xy()},
                                 {"G", c.G()}}},
                    {"block", {{"cells", b.cells}, {"particles", b.particles},
                               {"Ex", b.measured.Ex()}, {"Ey", b.measured.Ey()},
                               {"nu_xy", b.measured.nu_xy()}, {"G", b.measured.G()}}},
                    {"note", s.dem.calibration_note}});
  }
  txt << "  (block: the central 4 x 4 cells of a 40 x 40-spacing block under compression "
         "along x, along y and shear; it differs from the closed form by O(1/n^2), about "
         "5e-4 at n = 40: dem/README.md, \"Homogenisation\")\n";
  if (!o.quiet) out << txt.str();
  if (!o.json.empty())
    write_file_atomic(o.json, nlohmann::json{{"case", loaded.name},
                                             {"packing", packing_name(loaded.dem.packing)},
                                             {"spacing", loaded.dem.spacing},
                                             {"policies", rows}}
                                  .dump(2) + "\n");
  return 0;
}

}  // namespace

int cmd_calibrate(const CalibrateOptions& o, std::ostream& out) {
  const Scene s = load_scene(o.scene, o.sets);
  if (o.lattice) {
    if (!o.json.empty()) ensure_writable_file("--json", o.json);
    return calibrate_lattice(s, o, out);
  }
  std::vector<double> lambdas = o.lambdas;
  if (lambdas.empty()) lambdas = s.dem.lambdas;
  if (lambdas.size() < 2 && s.paper) lambdas = s.paper->lambdas;
  if (lambdas.size() < 2)
    throw InputError(s.file, "dem.lambda", "calibrate needs two or more lambdas (or --lambdas)");
  axial_reference_displacement(s);  // the scene must be an axial column
  if (!o.json.empty()) ensure_writable_file("--json", o.json);
  const dem::Calibration c = dem::calibrate(s, lambdas);
  if (!o.quiet) {
    out << s.name << " (" << packing_name(s.dem.packing) << ", spacing " << s.dem.spacing
        << " m, " << c.particles << " particles, d_a = " << fixed(c.d_a_mm, 4) << " mm)\n"
        << calibration_table_text(s, c);
  }
  const CalibrationCheck chk = check_calibration(s, c);
  if (!o.json.empty()) write_file_atomic(o.json, calibration_json(s, c).dump(2) + "\n");
  return chk.pass ? 0 : 1;
}

namespace {
// "a,b,c" -> {"a", "b", "c"}; empty: {}.
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

// The items of a --option list, each one of `names` (InputError naming the option otherwise).
template <class T>
std::vector<T> pick(const std::string& option, const std::string& text,
                    const std::vector<std::pair<std::string, T>>& names) {
  std::vector<T> out;
  for (const std::string& item : split_list(text)) {
    auto it = std::find_if(names.begin(), names.end(),
                           [&](const auto& n) { return n.first == item; });
    if (it == names.end()) {
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n.first;
      throw InputError("command line", option, "\"" + item + "\" is not one of " + all);
    }
    out.push_back(it->second);
  }
  if (out.empty()) throw InputError("command line", option, "give one or more values");
  return out;
}
}  // namespace

int cmd_transfer(const TransferCmdOptions& o, std::ostream& out) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cases = default_cases_dir();
  TransferOptions to;
  to.cache_dir = calibration_cache_dir();
  to.fem_cache_dir = default_fem_cache_dir();
  to.progress = !o.quiet;
  const std::vector<std::pair<std::string, std::string>> scene_files{
      {"fixed_beam", "fixed_beam.toml"}, {"cantilever", "cantilever.toml"},
      {"simply_supported", "simply_supported.toml"}, {"axial_mesh2", "axial_mesh2.toml"},
      {"deep_beam", "transfer/deep_beam.toml"}};
  // Asked by name only (not in the default five): the plane-strain row (issue 26).
  std::vector<std::pair<std::string, std::string>> named = scene_files;
  named.push_back({"fixed_beam_plane_strain", "transfer/fixed_beam_plane_strain.toml"});
  std::vector<std::string> files;
  if (!o.scenes.empty()) {
    files = pick("--scenes", o.scenes, named);
  } else {
    for (const auto& [name, f] : scene_files)
      if (!o.quick || name == "fixed_beam" || name == "deep_beam") files.push_back(f);
  }
  for (const std::string& f : files) to.scenes.push_back((fs::path(cases) / f).string());
  if (o.quick) to.rows = {5, 10};
  if (!o.packings.empty())
    to.packings = pick<Packing>("--packings", o.packings,
                                {{"square", Packing::square},
                                 {"square_centered", Packing::square_centered},
                                 {"hexagonal", Packing::hexagonal}});
  if (!o.policies.empty())
    to.policies = pick<CalibrationPolicy>("--policies", o.policies,
                                          {{"paper", CalibrationPolicy::paper},
                                           {"column", CalibrationPolicy::column},
                                           {"lattice", CalibrationPolicy::lattice},
                                           {"section", CalibrationPolicy::section}});
  if (!o.rows.empty()) {
    // Two rows or more make a body; 200 rows across the fixed beam's depth are already about
    // 280 000 particles (dem.max_particles refuses larger ones with its own message).
    to.rows.clear();
    for (const std::string& item : split_list(o.rows)) {
      size_t used = 0;
      int n = 0;
      try {
        n = std::stoi(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != item.size() || n < 2 || n > 200)
        throw InputError("command line", "--rows",
                         "\"" + item + "\" is not a whole number in [2, 200]");
      to.rows.push_back(n);
    }
    if (to.rows.empty()) throw InputError("command line", "--rows", "give one or more values");
  }
  const std::string dir = o.out_dir.empty()
                              ? (fs::path(build_dir_of_executable()) / "transfer").string()
                              : o.out_dir;
  ensure_dir(dir);
  const std::vector<TransferRow> rows = transfer_table(to, &out);
  const std::string md = transfer_md(rows);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file_atomic((fs::path(dir) / "transfer.csv").string(), transfer_csv(rows));
  write_file_atomic((fs::path(dir) / "transfer.svg").string(), transfer_svg(rows));
  write_file_atomic((fs::path(dir) / "transfer_fibre_top.svg").string(), transfer_svg(rows, "top"));
  write_file_atomic((fs::path(dir) / "transfer_fibre_bottom.svg").string(),
                    transfer_svg(rows, "bottom"));
  write_file_atomic((fs::path(dir) / "transfer.md").string(),
                    "# Transfer table\n\nDEM/FEM against the converged FEM of the same body, "
                    "the FEM asked at the DEM's particles and windows (compare_case); the "
                    "policies are chosen before each solve (cases/README.md, dem.calibration). "
                    "Deflection: midspan particle nearest the centre (cantilever: the tip, "
                    "column: the top edge mean); fibres: the midspan fibre bands, two cells "
                    "wide and 1.5 row pitches deep from the top and bottom edges (dem/README.md, "
                    "\"Windows\"), judged; the one-cell edge windows beside them, not judged "
                    "(under the section policy they read 1 - delta/2 by construction). The "
                    "reference: Q4 to 2e-5 on the deflection, the bands and the midspan moment."
                    "\n\n" + md + "\nWall time " + fixed(wall, 1) + " s.\n");
  if (!o.quiet) out << md;
  out << "transfer: " << rows.size() << " ratios in " << fixed(wall, 1) << " s; table in " << dir
      << "/transfer.md, charts transfer.svg, transfer_fibre_top.svg, transfer_fibre_bottom.svg\n";
  return 0;
}

int cmd_verify(const VerifyOptions& opt, std::ostream& out) {
  const auto t0 = std::chrono::steady_clock::now();
  VerifyOptions o = opt;
  if (o.cases_dir.empty()) o.cases_dir = default_cases_dir();
  if (o.out_dir.empty()) o.out_dir = default_verify_dir();
  if (!fs::is_directory(o.cases_dir))
    throw InputError("--cases", o.cases_dir, "not a folder of scene files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(o.cases_dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError("--cases", o.cases_dir, "holds no *.toml scene");
  const bool root = fem::stack::rank() == 0;

  // Load everything first: a bad scene stops the run before any result is written.
  std::vector<Scene> scenes;
  std::map<std::string, std::string> file_of_name;
  for (const auto& f : files) {
    scenes.push_back(load_scene(f));
    scene_metrics(scenes.back());  // compare.metrics, .require and .allow_unconverged names
    // A name is the stem of a case's files: a second case of that name would overwrite them.
    const auto [it, fresh] = file_of_name.emplace(scenes.back().name, f);
    if (!fresh)
      throw InputError(f, "name", "\"" + scenes.back().name + "\" is also the name of " +
                                      it->second + " (each case of a verify needs its own name)");
  }
  if (fem::stack::rank() == 0)
    for (const Scene& s : scenes) warn_deprecated(s);
  for (Scene& s : scenes) dem::resolve_calibration(s, calibration_cache_dir());
  OutputFolder folder(o.out_dir, "--out", root, [&](const std::string& m) {
    if (!o.quiet) std::cerr << "bbm: note: " << m << "\n";
  });
  o.out_dir = folder.dir();  // every file of this verify is staged there first

  nlohmann::json results = nlohmann::json::array(), calibrations = nlohmann::json::array();
  std::string csv = csv_header();
  std::ostringstream md, cal_md, cases_md;
  std::vector<std::string> failures, solver_failures;
  std::vector<CaseComparison> done;

  for (const Scene& s : scenes) {
    if (!(s.analytic == AnalyticKind::axial && s.paper && s.paper->lambdas.size() >= 2))
      continue;
    const dem::Calibration c = dem::calibrate(s, s.paper->lambdas);
    const CalibrationCheck chk = check_calibration(s, c);
    calibrations.push_back(calibration_json(s, c));
    if (!o.quiet)
      out << s.name << " (" << packing_name(s.dem.packing) << ", " << c.particles
          << " particles): Table 1 within " << fixed(100 * chk.worst_rel, 2) << "% (tolerance "
          << fixed(100 * s.paper->tolerance, 1) << "%) " << (chk.pass ? "pass" : "FAIL") << "\n"
          << calibration_table_text(s, c);
    cal_md << "### " << s.name << " (" << packing_name(s.dem.packing) << ", spacing "
           << s.dem.spacing << " m, " << c.particles << " particles, " << c.bonds << " bonds)\n\n"
           << calibration_table_md(s, c) << "\nTable 1 tolerance " << 100 * s.paper->tolerance
           << " %, worst difference " << fixed(100 * chk.worst_rel, 3) << " %: **"
           << (chk.pass ? "pass" : "FAIL") << "**\n\n";
    if (chk.checked && !chk.pass)
      failures.push_back(s.name + ": Table 1 difference " + fixed(100 * chk.worst_rel, 3) +
                         "% exceeds " + fixed(100 * s.paper->tolerance, 2) + "%");
  }

  for (const Scene& s : scenes) {
    CompareOptions co;
    co.out_dir = o.out_dir;
    co.dem.threads = o.threads;
    co.fem_cache_dir = fem_cache_dir_of(o.fem_cache, o.fem_cache_dir);
    CaseComparison c = compare_case(s, s.dem.lambda(), co);
    check_finite(s, c.dem_metrics);
    if (root && !o.quiet) warn(c);  // --quiet: errors and failures only
    done.push_back(std::move(c));
  }
  // Across particle-size families first: it flags metrics singular and skips their gates.
  const std::vector<FamilyTrend> trends = particle_size_families(done);
  for (const CaseComparison& c : done) {
    const Scene& s = c.scene;
    results.push_back(in_place(case_json(c), folder));
    csv += csv_rows(c);
    if (!o.quiet) print_case(c, out);
    for (const auto& g : c.gates)
      if (!g.skipped && !g.pass) failures.push_back(gate_failure(c, g));
    add_unconverged(c, failures);
    if (c.dem.failed()) solver_failures.push_back(c.dem.failure);
    cases_md << "### " << s.name << ": " << s.description << "\n\n"
             << packing_name(s.dem.packing) << ", spacing " << s.dem.spacing << " m, lambda "
             << c.lambda << ", " << c.dem.result.particles << " particles, "
             << c.dem.result.bond_count << " bonds, DEM " << fixed(c.dem.result.wall_s * 1e3, 1)
             << " ms; FEM Q" << c.scene.fem.degree << " " << c.fem.finest.dofs << " DOFs, "
             << c.fem.levels.size() << " levels, " << fixed(c.fem.wall_s * 1e3, 1) << " ms"
             << tolerance_note(c.fem) << ".\n\n"
             << (c.fem_degree_choice.empty() ? "" : c.fem_degree_choice + ".\n\n")
             << failure_md(c) << body_md(c) << "\n" << table3_md(c) << "\n" << extremes_md(c)
             << "\n" << uncertified_md(c) << reading_md(c) << "\n";
  }

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<const CaseComparison*> ptrs;
  for (const auto& c : done) ptrs.push_back(&c);
  md << "# Verification report\n\n"
     << "DEM-BBM (Varga and Cermak 2023) against a converged plane-elasticity FEM reference. "
        "Every FEM value is the finest level of a convergence study and carries its verdict: "
        "converged (± a bound on its error from the last changes, fem_reference/convergence.cc), "
        "exact, not converged or undetermined (with the reason), or singular (growing at the "
        "corner's Williams rate, with the exponents and where it sits); DEM values are exact for "
        "the discrete model (static) or carry the explicit run's bound; gates apply to exact and "
        "converged values only. Stresses are compared coarse-grained: the consistent particle stress "
        "summed over windows of 2 x 2 primitive cells against the FEM averaged over the same "
        "windows, eq. (10) as printed beside it against disc averages. FEM field extremes at "
        "clamped corners do not converge and are flagged singular, never gated; so is a metric "
        "that grows as the discs shrink across a particle-size family.\n\n"
     << "## Table 3 and well-posed comparisons\n\n" << cases_md.str()
     << "## Particle-size families\n\n" << families_md(trends) << "\n"
     << "## Gates\n\n" << gates_md(ptrs) << "\n"
     << "## Calibration of lambda on the axial column (section 3, Tables 1 and 2)\n\n"
     << cal_md.str() << "\nTotal wall time " << fixed(wall, 2) << " s.\n";
  if (root) {
    write_file_atomic((fs::path(o.out_dir) / "calibration.json").string(),
                      calibrations.dump(2) + "\n");
    write_file_atomic((fs::path(o.out_dir) / "results.csv").string(), csv);
    write_file_atomic((fs::path(o.out_dir) / "report.md").string(), folder.final_paths(md.str()));
    write_file_atomic((fs::path(o.out_dir) / "results.json").string(), results.dump(2) + "\n");
    folder.commit();
  }
  for (const auto& f : failures) out << "FAIL " << f << "\n";
  const bool failed = !failures.empty() || !solver_failures.empty();
  if (!o.quiet || failed)
    out << "verify: " << scenes.size() << " scene(s), "
      << (failures.empty() && solver_failures.empty()
              ? "all checks pass"
              : std::to_string(failures.size() + solver_failures.size()) + " FAILED")
      << " in " << fixed(wall, 2) << " s; report in " << folder.target() << "/report.md\n";
  throw_solver_failures(solver_failures);
  return failures.empty() ? 0 : 1;
}

}  // namespace bbm::compare

// bbm run: one scene, every lambda of its series against one FEM study, into an output folder.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <memory>
#include <unistd.h>

#include "compare/cli/commands.h"
#include "compare/cli/shared.h"
#include "compare/report/case_report.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "compare/requirements.h"
#include "dem/policy.h"
#include "dem/run.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

using namespace cli;
namespace fs = std::filesystem;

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

// --frame-every: a note when it cannot apply, and the frame budget, before anything is written.
void check_frames(const RunOptions& o, const Scene& s, bool root) {
  if (o.frame_every > 0 && (!o.dem || s.dem.solver == DemSolver::static_solve) && root)
    std::cerr << "bbm: note: --frame-every is ignored: "
              << (o.dem ? "dem.solver = \"static\" has no time steps (frames need "
                          "--set dem.solver=explicit)"
                        : "--only fem runs no DEM")
              << "\n";
  if (!(o.frame_every > 0 && o.dem && s.dem.solver == DemSolver::explicit_dynamics)) return;
  const dem::FrameEstimate e = dem::estimate_frames(s, s.dem.lambda(), o.frame_every);
  const double gib = 1024.0 * 1024.0 * 1024.0;
  const double per_lambda = static_cast<double>(s.dem.lambdas.size());
  if (e.frames * per_lambda > static_cast<double>(o.max_frames) || e.bytes * per_lambda > gib)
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

// The comparison options of one lambda of the series. The gated (first) lambda's files are
// dem_<case>.vtp as in verify, the others dem_<case>_lambda<l>; every lambda after the first
// reuses the first one's FEM study (it does not depend on lambda).
CompareOptions lambda_options(const RunOptions& o, const Scene& s, double lam,
                              const std::string& dir, bool root, bool quiet,
                              const std::vector<CaseComparison>& done) {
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
  return co;
}

// What a run's cases add up to: results.json's array, the CSV, and the failures.
struct RunOutcome {
  nlohmann::json all = nlohmann::json::array();
  std::string csv = csv_header();
  std::vector<std::string> failures, solver_failures;
  std::vector<CaseComparison> done;
};

void add_case(CaseComparison c, const Scene& s, double lam, const OutputFolder& folder, bool root,
              bool quiet, std::ostream& out, RunOutcome& r) {
  check_finite(s, c.dem_metrics);
  if (root && !quiet) warn(c);  // --quiet: errors and failures only
  r.all.push_back(in_place(case_json(c), folder));
  r.csv += csv_rows(c);
  if (!quiet) print_case(c, out);
  for (const auto& g : c.gates)
    if (!g.skipped && !g.pass) r.failures.push_back(gate_failure(c, g));
  if (lam == s.dem.lambda()) add_unconverged(c, r.failures);
  if (c.dem.failed()) r.solver_failures.push_back(c.dem.failure);
  r.done.push_back(std::move(c));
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
  check_frames(o, s, root);
  if (!o.json.empty() && root) ensure_writable_file("--json", o.json);
  // Written whole into a staging folder, moved in at the end (compare/report/output_folder.h).
  OutputFolder folder(target, "--out", root, [&](const std::string& m) {
    if (!quiet) std::cerr << "bbm: note: " << m << "\n";
  });
  const std::string& dir = folder.dir();
  RunOutcome r;
  const std::vector<double> lambdas = o.dem ? s.dem.lambdas : std::vector<double>{s.dem.lambda()};
  for (double lam : lambdas)
    add_case(compare_case(s, lam, lambda_options(o, s, lam, dir, root, quiet, r.done)), s, lam,
             folder, root, quiet, out, r);
  if (!root) {
    if (!r.solver_failures.empty()) throw SolverError(r.solver_failures.front());
    return r.failures.empty() ? 0 : 1;
  }
  const std::string dump = r.all.dump(2) + "\n";
  write_file_atomic((fs::path(dir) / "results.csv").string(), r.csv);
  write_file_atomic((fs::path(dir) / "report.md").string(),
                    folder.final_paths(run_report(s, r.done)));
  write_file_atomic((fs::path(dir) / "results.json").string(), dump);  // the manifest
  folder.commit();
  if (!o.json.empty()) write_file_atomic(o.json, dump);
  if (!quiet) out << "bbm: report in " << (fs::path(folder.target()) / "report.md").string() << "\n";
  for (const auto& f : r.failures) std::cerr << "bbm: FAIL " << f << "\n";
  throw_solver_failures(r.solver_failures);
  return r.failures.empty() ? 0 : 1;
}

}  // namespace bbm::compare

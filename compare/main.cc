// bbm: the command-line front end of the DEM-BBM vs FEM verification suite.
//
// The only place that turns exceptions into messages and exit codes:
//   0 success, 1 a gate or tolerance failed, 2 bad input, 3 a solver failed, 4 an output could
//   not be written (a full disk, a folder made read-only during the run: the OS reason is named).
#include <CLI/CLI.hpp>
#include <iostream>
#include <set>

#include "cases/scene.h"
#include "cases/nearest.h"
#include "compare/commands.h"
#include "compare/failure.h"
#include "compare/paths.h"
#include "compare/study.h"
#include "dem/alloc_tuning.h"
#include "dem/thread_tuning.h"
#include "fem_reference/stack.h"

int main(int argc, char** argv) {
  using namespace bbm;
  tune_allocator_for_the_cli();
  // Loads nothing: the FEM stack (and MPI, under mpirun) comes with the first FEM solve.
  fem::stack::Session fem_stack(argc, argv);
  CLI::App app{"bbm: DEM-BBM vs FEM verification suite (Varga & Cermak 2023)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("bbm ") + BBM_VERSION);
  // Options and the scene in any order: each --set takes one key=value, never the scene.
  app.positionals_at_end(false);
  // One line for a command-line error too, like every other bad input.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("bbm: error: command line: ") + e.what() + " (see bbm --help)\n";
  });
  std::vector<std::string> sets;
  auto parse_sets = [&]() {
    std::vector<Override> out;
    for (const auto& s : sets) out.push_back(parse_override(s));
    return out;
  };

  compare::RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "Solve one scene and report its metrics");
  run_cmd->footer("Example: bbm run cases/fixed_beam.toml --set dem.spacing=0.05 --out my_run");
  run_cmd->add_option("scene", run.scene, "scene file (*.toml)")->required();
  run_cmd->add_option("--set", sets, "override a scene key: --set dem.spacing=0.05")
      ->allow_extra_args(false);
  run_cmd->add_option("--out", run.out_dir,
                      "folder for results.json, results.csv, report.md and VTK files "
                      "(default: build/run/<case>/ beside this bbm)");
  run_cmd->add_option("--json", run.json, "write results.json here");
  run_cmd->add_flag("--quiet,-q", run.quiet, "print nothing but errors");
  std::string only;
  run_cmd->add_option("--only", only, "run one solver only: dem or fem")
      ->check(CLI::IsMember({"dem", "fem"}));
  run_cmd->add_option("--threads", run.threads,
                      "threads for the explicit DEM kernel (results are bitwise the same on any "
                      "count; the FEM runs one thread per MPI rank)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  run_cmd->add_option("--frame-every", run.frame_every,
                      "explicit runs: a VTK frame every N steps (t = 0 to the last step) and a .pvd")
      ->check(CLI::Range(0L, 1000000000L));
  bool no_cache = false;
  run_cmd->add_flag("--no-fem-cache", no_cache,
                    "solve every FEM level (default: reuse the levels solved before for the same "
                    "continuum problem, from build/cache/fem)");
  run_cmd->add_option("--fem-cache", run.fem_cache_dir,
                      "the FEM level cache folder (default: build/cache/fem beside this bbm)");
  run_cmd->add_option("--max-frames", run.max_frames,
                      "refuse a --frame-every that would write more frames (or more than 1 GiB)")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();

  compare::CalibrateOptions cal;
  std::string lambdas;
  auto* cal_cmd = app.add_subcommand("calibrate", "Fit d/d_a = a lambda^b on an axial column");
  cal_cmd->footer("Example: bbm calibrate cases/axial_mesh1.toml --lambdas 1.0,0.85,0.7,0.5");
  cal_cmd->add_option("scene", cal.scene, "axial column scene (*.toml)")->required();
  cal_cmd->add_option("--lambdas", lambdas, "comma-separated lambdas, e.g. 1.0,0.85,0.7,0.5");
  cal_cmd->add_option("--set", sets, "override a scene key")->allow_extra_args(false);
  cal_cmd->add_option("--json", cal.json, "write the calibration JSON here");
  cal_cmd->add_flag("--quiet,-q", cal.quiet, "print nothing but errors");
  cal_cmd->add_flag("--lattice", cal.lattice,
                    "any scene: each calibration policy's lambda and E_bond, the lattice's E_x, "
                    "nu, G in closed form and from block tests at the scene's packing and spacing");

  compare::VerifyOptions ver;
  auto* ver_cmd = app.add_subcommand("verify", "Run every shipped case and check the gates");
  ver_cmd->footer("Example: bbm verify --out my_verify");
  ver_cmd->add_option("--cases", ver.cases_dir,
                      "folder of scene files (default: the source tree's cases/, found from this "
                      "bbm's build folder)");
  ver_cmd->add_option("--out", ver.out_dir, "output folder (default: build/verify/ beside this bbm)");
  ver_cmd->add_flag("--quiet,-q", ver.quiet, "print nothing but errors and failures");
  ver_cmd->add_option("--threads", ver.threads, "threads, as for run")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  ver_cmd->add_flag("--no-fem-cache", no_cache, "as for run");
  ver_cmd->add_option("--fem-cache", ver.fem_cache_dir, "as for run");

  compare::StudyOptions study;
  bool study_no_cache = false;
  auto* study_cmd = app.add_subcommand(
      "study", "Accuracy against cost: sweep the DEM and the FEM of a scene or family");
  study_cmd->footer("Example: bbm study fixed_beam --quick   (or: bbm study --failure stability)");
  // Either a scene or family (issue 13's accuracy-cost sweep) or --failure NAME (issue 14's
  // failure studies); exactly one, checked below.
  auto* study_target = study_cmd->add_option(
      "target", study.target,
      "a scene file, or a scene name or family (the scene key `family`) in --cases");
  std::string failure_name;
  auto* study_failure = study_cmd->add_option(
      "--failure", failure_name,
      "instead of a target: where the methods fail, stability, locking, corner, resolution, "
      "solver or all "
      "(default folder build/study/failure/)");
  study_target->excludes(study_failure);
  study_failure->excludes(study_target);
  study_cmd->add_option("--cases", study.cases_dir,
                        "folder of scene files (default: the source tree's cases/)");
  study_cmd->add_option("--out", study.out_dir,
                        "folder for study.json, study.csv, report.md (default: "
                        "build/study/<target>/ beside this bbm)");
  study_cmd->add_flag("--quick", study.quick, "3 particle sizes and FEM levels to 3 (a first look)");
  study_cmd->add_option("--repetitions", study.repetitions, "timed repetitions per point (>= 3)")
      ->capture_default_str();
  study_cmd->add_flag("--no-fem-cache", study_no_cache, "as for run");
  study_cmd->add_flag("--quiet,-q", study.quiet, "print only the summary line");

  compare::TransferCmdOptions tra;
  auto* tra_cmd = app.add_subcommand(
      "transfer", "The transfer table: scenes x packings x sizes x calibration policies");
  tra_cmd->footer("Example: bbm transfer --quick --packings hexagonal");
  tra_cmd->add_option("--out", tra.out_dir, "output folder (default: build/transfer/)");
  tra_cmd->add_flag("--quick", tra.quick, "the fixed and deep beams at 5 and 10 rows only");
  tra_cmd->add_flag("--quiet,-q", tra.quiet, "print only the summary line");
  tra_cmd->add_option("--scenes", tra.scenes,
                      "subset, comma-separated: fixed_beam, cantilever, simply_supported, "
                      "axial_mesh2, deep_beam (default: all five; --quick: fixed and deep beams), "
                      "fixed_beam_plane_strain (by name only)");
  tra_cmd->add_option("--packings", tra.packings, "subset: square, square_centered, hexagonal");
  tra_cmd->add_option("--rows", tra.rows, "rows across the depth, e.g. 5,10,20 (default: "
                      "5,10,20,30,40)");
  tra_cmd->add_option("--policies", tra.policies, "subset: paper, column, lattice, section");

  std::string help_on;
  auto* help_cmd = app.add_subcommand("help", "Print this help, or a command's: bbm help run");
  help_cmd->add_option("command", help_on, "run, calibrate or verify");

  // An unknown command names itself and the commands (CLI11 would say "A subcommand is
  // required"), with the nearest as a guess.
  std::set<std::string> names;
  std::string list;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names.insert(sub->get_name());
    list += (list.empty() ? "" : ", ") + sub->get_name();
  }
  if (argc >= 2 && argv[1][0] != '-' && !names.count(argv[1])) {
    const std::string near = nearest_name(argv[1], names);
    std::cerr << "bbm: error: command line: unknown command \"" << argv[1] << "\""
              << (near.empty() ? "" : " (did you mean " + near + "?)") << "; the commands are "
              << list << " (see bbm --help)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*help_cmd) {
    for (CLI::App* sub : {run_cmd, cal_cmd, ver_cmd, study_cmd, tra_cmd})
      if (help_on == sub->get_name()) {
        std::cout << sub->help();
        return 0;
      }
    if (!help_on.empty()) {
      std::cerr << "bbm: error: command line: help: no command \"" << help_on
                << "\" (run, calibrate, verify, study, transfer)\n";
      return 2;
    }
    // app.help() would print the help of the selected subcommand (help itself).
    std::cout << app.get_formatter()->make_help(&app, "bbm", CLI::AppFormatMode::Normal);
    return 0;
  }
  // Huge pages (dem/alloc_tuning.h) pay where a process touches much memory; re-executing for
  // them costs 10-15 ms here (`bbm --version` 19 -> 34 ms), a sixth of a small DEM run. So: a
  // FEM study and every many-scene command (seconds), and a DEM-only run from 50 000 particles
  // (a static solve of about half a second). A scene that does not load is not judged here:
  // the command reports it.
  auto wants_huge_pages = [&]() {
    if (!*run_cmd || only != "dem") return true;
    try {
      return estimated_particles(load_scene(run.scene, parse_sets())) >= 5e4;
    } catch (...) {
      return false;
    }
  };
  // Threads beyond the processors this process may use only wait; and a waiting thread must
  // not spin on a core another process needs (dem/thread_tuning.h): OMP_WAIT_POLICY=passive,
  // which libgomp reads before main, hence the same single re-execution.
  run.threads = usable_threads(run.threads);
  ver.threads = usable_threads(ver.threads);
  const int threads = *run_cmd ? run.threads : *ver_cmd ? ver.threads : 1;
  bool reexec = threads > 1 && add_passive_wait_policy();
  if (wants_huge_pages()) reexec = add_huge_pages_tunable() || reexec;
  if (reexec) reexec_self(argv);  // once: what it added is in the environment now
  try {
    if (*run_cmd) {
      run.sets = parse_sets();
      if (only == "dem") run.fem = false;
      if (only == "fem") run.dem = false;
      run.fem_cache = !no_cache;
      return compare::cmd_run(run, std::cout);
    }
    if (*cal_cmd) {
      cal.sets = parse_sets();
      if (!lambdas.empty()) cal.lambdas = compare::parse_lambda_list(lambdas);
      return compare::cmd_calibrate(cal, std::cout);
    }
    if (*study_cmd && !failure_name.empty()) {
      std::string out = study.out_dir;
      if (out.empty()) {
        const std::string build = compare::build_dir_of_executable();
        if (build.empty()) compare::default_verify_dir();  // throws: say --out
        out = build + "/study/failure";
      }
      return compare::failure::run_failure_study(failure_name, out, study.quick, std::cout);
    }
    if (*study_cmd) {
      if (study.target.empty())
        throw InputError("", "study", "a scene, a family or --failure NAME is required");
      study.fem_cache_dir = compare::fem_cache_dir_of(!study_no_cache, "");
      return compare::cmd_study(study, std::cout);
    }
    if (*ver_cmd) {
      ver.fem_cache = !no_cache;
      return compare::cmd_verify(ver, std::cout);
    }
    if (*tra_cmd) return compare::cmd_transfer(tra, std::cout);
  } catch (const InputError& e) {
    std::cerr << "bbm: error: " << e.what() << "\n";
    return 2;
  } catch (const MechanismError& e) {
    std::cerr << "bbm: error: " << e.what() << "\n";
    return 2;
  } catch (const OutputError& e) {
    std::cerr << "bbm: error: output: " << e.what() << "\n";
    return 4;
  } catch (const SolverError& e) {
    std::cerr << "bbm: solver failed: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "bbm: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}

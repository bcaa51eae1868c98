// The subcommands of bbm as a table (compare/cli/subcommands.h): each registers its options
// with CLI11 and says how it runs once parsed.
#include "compare/cli/subcommands.h"

#include <CLI/CLI.hpp>
#include <memory>

#include "cases/errors.h"
#include "cases/scene.h"
#include "compare/cli/commands.h"
#include "compare/report/paths.h"
#include "compare/studies/failure.h"
#include "compare/studies/study.h"

namespace bbm::compare::cli {

namespace {

std::vector<Override> parse_sets(const std::vector<std::string>& sets) {
  std::vector<Override> out;
  for (const auto& s : sets) out.push_back(parse_override(s));
  return out;
}

Subcommand add_run(CLI::App& app) {
  struct State {
    RunOptions opts;
    std::vector<std::string> sets_text;
    std::string only;
    bool no_cache = false;
  };
  auto o = std::make_shared<State>();
  auto* run_cmd = app.add_subcommand("run", "Solve one scene and report its metrics");
  run_cmd->footer("Example: bbm run cases/fixed_beam.toml --set dem.spacing=0.05 --out my_run");
  run_cmd->add_option("scene", o->opts.scene, "scene file (*.toml)")->required();
  run_cmd->add_option("--set", o->sets_text, "override a scene key: --set dem.spacing=0.05")
      ->allow_extra_args(false);
  run_cmd->add_option("--out", o->opts.out_dir,
                      "folder for results.json, results.csv, report.md and VTK files "
                      "(default: build/run/<case>/ beside this bbm)");
  run_cmd->add_option("--json", o->opts.json, "write results.json here");
  run_cmd->add_flag("--quiet,-q", o->opts.quiet, "print nothing but errors");
  run_cmd->add_option("--only", o->only, "run one solver only: dem or fem")
      ->check(CLI::IsMember({"dem", "fem"}));
  run_cmd->add_option("--threads", o->opts.threads,
                      "threads for the explicit DEM kernel (results are bitwise the same on any "
                      "count; the FEM runs one thread per MPI rank)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  run_cmd->add_option("--frame-every", o->opts.frame_every,
                      "explicit runs: a VTK frame every N steps (t = 0 to the last step) and a .pvd")
      ->check(CLI::Range(0L, 1000000000L));
  run_cmd->add_flag("--no-fem-cache", o->no_cache,
                    "solve every FEM level (default: reuse the levels solved before for the same "
                    "continuum problem, from build/cache/fem)");
  run_cmd->add_option("--fem-cache", o->opts.fem_cache_dir,
                      "the FEM level cache folder (default: build/cache/fem beside this bbm)");
  run_cmd->add_option("--max-frames", o->opts.max_frames,
                      "refuse a --frame-every that would write more frames (or more than 1 GiB)")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  Subcommand sub;
  sub.app = run_cmd;
  sub.threads = &o->opts.threads;
  // Huge pages pay for a FEM study, and for a DEM-only run from 50 000 particles (a static solve
  // of about half a second); a scene that does not load is not judged here: the command says.
  sub.wants_huge_pages = [o]() {
    if (o->only != "dem") return true;
    try {
      return estimated_particles(load_scene(o->opts.scene, parse_sets(o->sets_text))) >= 5e4;
    } catch (...) {
      return false;
    }
  };
  sub.run = [o]() {
    o->opts.sets = parse_sets(o->sets_text);
    if (o->only == "dem") o->opts.fem = false;
    if (o->only == "fem") o->opts.dem = false;
    o->opts.fem_cache = !o->no_cache;
    return cmd_run(o->opts, std::cout);
  };
  return sub;
}

Subcommand add_calibrate(CLI::App& app) {
  struct State {
    CalibrateOptions opts;
    std::vector<std::string> sets_text;
    std::string lambdas;
  };
  auto o = std::make_shared<State>();
  auto* cal_cmd = app.add_subcommand("calibrate", "Fit d/d_a = a lambda^b on an axial column");
  cal_cmd->footer("Example: bbm calibrate cases/axial_mesh1.toml --lambdas 1.0,0.85,0.7,0.5");
  cal_cmd->add_option("scene", o->opts.scene, "axial column scene (*.toml)")->required();
  cal_cmd->add_option("--lambdas", o->lambdas, "comma-separated lambdas, e.g. 1.0,0.85,0.7,0.5");
  cal_cmd->add_option("--set", o->sets_text, "override a scene key")->allow_extra_args(false);
  cal_cmd->add_option("--json", o->opts.json, "write the calibration JSON here");
  cal_cmd->add_flag("--quiet,-q", o->opts.quiet, "print nothing but errors");
  cal_cmd->add_flag("--lattice", o->opts.lattice,
                    "any scene: each calibration policy's lambda and E_bond, the lattice's E_x, "
                    "nu, G in closed form and from block tests at the scene's packing and spacing");
  Subcommand sub;
  sub.app = cal_cmd;
  sub.threads = nullptr;
  sub.run = [o]() {
    o->opts.sets = parse_sets(o->sets_text);
    if (!o->lambdas.empty()) o->opts.lambdas = parse_lambda_list(o->lambdas);
    return cmd_calibrate(o->opts, std::cout);
  };
  return sub;
}

Subcommand add_verify(CLI::App& app) {
  struct State {
    VerifyOptions opts;
    bool no_cache = false;
  };
  auto o = std::make_shared<State>();
  auto* ver_cmd = app.add_subcommand("verify", "Run every shipped case and check the gates");
  ver_cmd->footer("Example: bbm verify --out my_verify");
  ver_cmd->add_option("--cases", o->opts.cases_dir,
                      "folder of scene files (default: the source tree's cases/, found from this "
                      "bbm's build folder)");
  ver_cmd->add_option("--out", o->opts.out_dir, "output folder (default: build/verify/ beside this bbm)");
  ver_cmd->add_flag("--quiet,-q", o->opts.quiet, "print nothing but errors and failures");
  ver_cmd->add_option("--threads", o->opts.threads, "threads, as for run")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  ver_cmd->add_flag("--no-fem-cache", o->no_cache, "as for run");
  ver_cmd->add_option("--fem-cache", o->opts.fem_cache_dir, "as for run");
  Subcommand sub;
  sub.app = ver_cmd;
  sub.threads = &o->opts.threads;
  sub.run = [o]() {
    o->opts.fem_cache = !o->no_cache;
    return cmd_verify(o->opts, std::cout);
  };
  return sub;
}

Subcommand add_study(CLI::App& app) {
  struct State {
    StudyOptions opts;
    std::string failure;
    bool no_cache = false;
  };
  auto o = std::make_shared<State>();
  auto* study_cmd = app.add_subcommand(
      "study", "Accuracy against cost: sweep the DEM and the FEM of a scene or family");
  study_cmd->footer("Example: bbm study fixed_beam --quick   (or: bbm study --failure stability)");
  // Either a scene or family (issue 13's accuracy-cost sweep) or --failure NAME (issue 14's
  // failure studies); exactly one, checked below.
  auto* study_target = study_cmd->add_option(
      "target", o->opts.target,
      "a scene file, or a scene name or family (the scene key `family`) in --cases");
  auto* study_failure = study_cmd->add_option(
      "--failure", o->failure,
      "instead of a target: where the methods fail, stability, locking, corner, resolution, "
      "solver or all "
      "(default folder build/study/failure/)");
  study_target->excludes(study_failure);
  study_failure->excludes(study_target);
  study_cmd->add_option("--cases", o->opts.cases_dir,
                        "folder of scene files (default: the source tree's cases/)");
  study_cmd->add_option("--out", o->opts.out_dir,
                        "folder for o->json, o->csv, report.md (default: "
                        "build/study/<target>/ beside this bbm)");
  study_cmd->add_flag("--quick", o->opts.quick, "3 particle sizes and FEM levels to 3 (a first look)");
  study_cmd->add_option("--repetitions", o->opts.repetitions, "timed repetitions per point (>= 3)")
      ->capture_default_str();
  study_cmd->add_flag("--no-fem-cache", o->no_cache, "as for run");
  study_cmd->add_flag("--quiet,-q", o->opts.quiet, "print only the summary line");
  Subcommand sub;
  sub.app = study_cmd;
  sub.threads = nullptr;
  sub.run = [o]() {
    if (!o->failure.empty()) {
      std::string out = o->opts.out_dir;
      if (out.empty()) {
        const std::string build = build_dir_of_executable();
        if (build.empty()) default_verify_dir();  // throws: say --out
        out = build + "/study/failure";
      }
      return failure::run_failure_study(o->failure, out, o->opts.quick, std::cout);
    }
    if (o->opts.target.empty())
      throw InputError("", "study", "a scene, a family or --failure NAME is required");
    o->opts.fem_cache_dir = fem_cache_dir_of(!o->no_cache, "");
    return cmd_study(o->opts, std::cout);
  };
  return sub;
}

Subcommand add_transfer(CLI::App& app) {
  struct State {
    TransferCmdOptions opts;
  };
  auto o = std::make_shared<State>();
  auto* tra_cmd = app.add_subcommand(
      "transfer", "The transfer table: scenes x packings x sizes x calibration policies");
  tra_cmd->footer("Example: bbm transfer --quick --packings hexagonal");
  tra_cmd->add_option("--out", o->opts.out_dir, "output folder (default: build/transfer/)");
  tra_cmd->add_flag("--quick", o->opts.quick, "the fixed and deep beams at 5 and 10 rows only");
  tra_cmd->add_flag("--quiet,-q", o->opts.quiet, "print only the summary line");
  tra_cmd->add_option("--scenes", o->opts.scenes,
                      "subset, comma-separated: fixed_beam, cantilever, simply_supported, "
                      "axial_mesh2, deep_beam (default: all five; --quick: fixed and deep beams), "
                      "fixed_beam_plane_strain (by name only)");
  tra_cmd->add_option("--packings", o->opts.packings, "subset: square, square_centered, hexagonal");
  tra_cmd->add_option("--rows", o->opts.rows, "rows across the depth, e.g. 5,10,20 (default: "
                      "5,10,20,30,40)");
  tra_cmd->add_option("--policies", o->opts.policies, "subset: paper, column, lattice, section");
  Subcommand sub;
  sub.app = tra_cmd;
  sub.threads = nullptr;
  sub.run = [o]() { return cmd_transfer(o->opts, std::cout); };
  return sub;
}

}  // namespace

std::vector<Subcommand> subcommands(CLI::App& app) {
  return {add_run(app), add_calibrate(app), add_verify(app), add_study(app), add_transfer(app)};
}

}  // namespace bbm::compare::cli

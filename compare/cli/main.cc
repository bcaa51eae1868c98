// bbm: the command-line front end of the DEM-BBM vs FEM verification suite.
//
// The only place that turns exceptions into messages and exit codes:
//   0 success, 1 a gate or tolerance failed, 2 bad input, 3 a solver failed, 4 an output could
//   not be written (a full disk, a folder made read-only during the run: the OS reason is named).
#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <set>

#include "cases/scene.h"
#include "cases/nearest.h"
#include "compare/cli/subcommands.h"
#include "dem/alloc_tuning.h"
#include "dem/thread_tuning.h"
#include "fem_reference/stack.h"

namespace {

// The only place that turns exceptions into messages and exit codes (see above).
int run_guarded(const std::function<int()>& command) {
  using namespace bbm;
  try {
    return command();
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

}  // namespace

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
  std::vector<compare::cli::Subcommand> table = compare::cli::subcommands(app);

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
    for (const compare::cli::Subcommand& sub : table)
      if (help_on == sub.app->get_name()) {
        std::cout << sub.app->help();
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
  const compare::cli::Subcommand* chosen = nullptr;
  for (const compare::cli::Subcommand& sub : table)
    if (*sub.app) chosen = &sub;
  if (!chosen) return 0;
  // Huge pages (dem/alloc_tuning.h) pay where a process touches much memory; re-executing for
  // them costs 10-15 ms here (`bbm --version` 19 -> 34 ms), a sixth of a small DEM run. So: a
  // FEM study and every many-scene command (seconds), and a DEM-only run from 50 000 particles.
  // Threads beyond the processors this process may use only wait; and a waiting thread must
  // not spin on a core another process needs (dem/thread_tuning.h): OMP_WAIT_POLICY=passive,
  // which libgomp reads before main, hence the same single re-execution.
  for (const compare::cli::Subcommand& sub : table)
    if (sub.threads) *sub.threads = usable_threads(*sub.threads);
  const int threads = chosen->threads ? *chosen->threads : 1;
  bool reexec = threads > 1 && add_passive_wait_policy();
  if (chosen->wants_huge_pages()) reexec = add_huge_pages_tunable() || reexec;
  if (reexec) reexec_self(argv);  // once: what it added is in the environment now
  return run_guarded(chosen->run);
}

// bbm's subcommands as a table: each registers its options with CLI11 and runs once parsed.
#pragma once

#include <functional>
#include <vector>

namespace CLI {
class App;
}

namespace bbm::compare::cli {

struct Subcommand {
  CLI::App* app = nullptr;
  int* threads = nullptr;  // the --threads option's value, or null for a command without one
  // The command runs (after the options are parsed); throws bbm::Error for bad input or a
  // failed solver, which main turns into one line and an exit code.
  std::function<int()> run;
  // Whether huge pages pay for this invocation (dem/alloc_tuning.h): true but for a small
  // DEM-only run.
  std::function<bool()> wants_huge_pages = [] { return true; };
};

// run, calibrate, verify, study, transfer, registered on `app` in that order.
std::vector<Subcommand> subcommands(CLI::App& app);

}  // namespace bbm::compare::cli

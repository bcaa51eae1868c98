// The CLI's commands as library calls: each returns the process exit code (0 ok, 1 a gate or
// tolerance failed) and throws bbm::Error for bad input or solver failure, which main() turns
// into one line and exit code 2 (input) or 3 (solver).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "cases/scene.h"

namespace bbm::compare {

struct RunOptions {
  std::string scene;
  std::vector<Override> sets;
  std::string out_dir;  // empty: <build>/run/<case> (compare/report/paths.h)
  std::string json;     // empty: no JSON file
  bool quiet = false;
  int threads = 1;
  long frame_every = 0;  // explicit runs: a VTK frame every N steps
  long max_frames = 200;  // refuse a --frame-every that would write more (or more than 1 GiB)
  bool dem = true, fem = true;  // which solvers to run
  bool fem_cache = true;         // reuse solved FEM levels (fem.h, LevelCache)
  std::string fem_cache_dir;     // empty: default_fem_cache_dir()
};
int cmd_run(const RunOptions& o, std::ostream& out);

struct CalibrateOptions {
  std::string scene;
  std::vector<Override> sets;
  std::vector<double> lambdas;  // empty: the scene's dem.lambda list (or the paper's)
  std::string json;
  bool quiet = false;
  // Any scene: every calibration policy's parameters and the lattice's E, nu, G (closed form
  // and block tests) at its packing and spacing, instead of the column fit.
  bool lattice = false;
};
int cmd_calibrate(const CalibrateOptions& o, std::ostream& out);

struct VerifyOptions {
  std::string cases_dir;  // empty: <source>/cases, found from the executable (compare/report/paths.h)
  std::string out_dir;    // empty: <build>/verify
  bool quiet = false;
  int threads = 1;  // explicit DEM kernel (cases with dem.solver = "explicit")
  bool fem_cache = true;      // as for run
  std::string fem_cache_dir;  // empty: default_fem_cache_dir()
};

// The FEM cache folder an invocation uses ("" for none).
std::string fem_cache_dir_of(bool on, const std::string& dir);
int cmd_verify(const VerifyOptions& o, std::ostream& out);

struct TransferCmdOptions {
  std::string out_dir;  // empty: <build>/transfer
  bool quick = false;   // the fixed and deep beams at 5 and 10 rows only
  bool quiet = false;
  // Subsets of the table (comma-separated; empty: all): scene names (fixed_beam, cantilever,
  // simply_supported, axial_mesh2, deep_beam), packings, rows across the depth, policies.
  std::string scenes, packings, rows, policies;
};
// The transfer table (compare/studies/transfer.h): transfer.md, transfer.csv and transfer.svg.
int cmd_transfer(const TransferCmdOptions& o, std::ostream& out);

// bbm study (compare/cli/study.cc; the options in compare/studies/study.h).
struct StudyOptions;
int cmd_study(const StudyOptions& o, std::ostream& out);

// "1.0,0.85,0.7" -> {1.0, 0.85, 0.7}; throws InputError("command line", "--lambdas", ...).
std::vector<double> parse_lambda_list(const std::string& text);

}  // namespace bbm::compare

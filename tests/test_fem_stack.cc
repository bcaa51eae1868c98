// The FEM stack is loaded only by a command that solves the FEM (issue 13): which shared
// libraries a bbm process maps, read from the dynamic loader's own trace (LD_DEBUG=files prints
// "file=<library> ..." for every library it loads, dlopen()ed ones included).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sys/wait.h>
#include <unistd.h>

#include "test_util.h"

namespace fs = std::filesystem;

namespace {

struct Traced {
  int code = -1;
  std::string loader;  // the loader's trace (stderr)
};

Traced traced(const std::string& args, const std::string& prefix = "") {
  const fs::path dir = bbm::test::fresh_dir("bbm_stack_");
  const std::string e = (dir / "err").string();
  const std::string cmd = "LD_DEBUG=files " + prefix + std::string(BBM_CLI) + " " + args +
                          " >/dev/null 2>" + e;
  const int status = std::system(cmd.c_str());
  Traced t;
  t.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  t.loader = bbm::test::slurp(e);
  return t;
}

// Any mention in the trace: the library was looked up or loaded.
bool loads(const Traced& t, const std::string& lib) {
  return t.loader.find(lib) != std::string::npos;
}

const std::string kScene = BBM_SOURCE_DIR "/cases/fixed_beam.toml";

}  // namespace

// --only dem, calibrate, --help and --version load neither our FEM library nor deal.II nor MPI.
TEST(FemStack, DemOnlyCommandsLoadNoFemStack) {
  const fs::path out = bbm::test::fresh_dir("bbm_stack_dem_");
  for (const std::string& args :
       {"run " + kScene + " --only dem --quiet --out " + out.string(), std::string("--help"),
        std::string("--version"),
        std::string("calibrate " BBM_SOURCE_DIR "/cases/axial_mesh1.toml --quiet")}) {
    const Traced t = traced(args);
    EXPECT_EQ(t.code, 0) << args << "\n" << t.loader.substr(0, 2000);
    EXPECT_FALSE(loads(t, "libbbm_fem")) << args;
    EXPECT_FALSE(loads(t, "libdeal")) << args;
    EXPECT_FALSE(loads(t, "libmpi")) << args;
    EXPECT_FALSE(loads(t, "libbbm_dem_amg")) << args;  // the direct static solve's default
    EXPECT_FALSE(loads(t, "libtrilinos_ml")) << args;
    EXPECT_TRUE(loads(t, "libc.so")) << "the trace itself works: " << args;
  }
}

// dem.static_solver = "amg" loads the multigrid library (and through it ML and MPI) on its
// solve, still without the FEM's library or deal.II.
TEST(FemStack, AmgStaticSolveLoadsItsOwnLibraryOnly) {
  const fs::path out = bbm::test::fresh_dir("bbm_stack_amg_");
  // The run starts Open MPI, whose allocations outlive MPI_Finalize: under the sanitizer build
  // the leak check is off for this process only (Makefile, test-sanitize); ASan's other checks
  // stay on. Without a sanitizer the variable is ignored.
  const Traced t = traced("run " + kScene + " --only dem --quiet --set dem.static_solver=amg --out " +
                              out.string(),
                          "ASAN_OPTIONS=\"$ASAN_OPTIONS:detect_leaks=0\" ");
  // Exit 1: the fixed beam's exact-statics gate on V (a 1e-9 band) cannot be judged on the
  // iterative solve's error bar (2e-9 relative); the run itself succeeded (a failed solve is 3).
  EXPECT_EQ(t.code, 1) << t.loader.substr(0, 2000);
  EXPECT_TRUE(loads(t, "libbbm_dem_amg.so"));
  EXPECT_TRUE(loads(t, "libtrilinos_ml"));
  EXPECT_FALSE(loads(t, "libbbm_fem"));
  EXPECT_FALSE(loads(t, "libdeal"));
}

// The control: a run with the FEM does load it (through dlopen, on its first solve), and its
// answer is the one the combined run gives (Cli.OnlyFemIsTheCombinedRunsFem). Without the FEM
// cache: a run whose levels are all cached solves nothing and loads nothing
// (FemCache.AWarmCacheLoadsNoFemLibrary), and other tests warm the build's cache.
TEST(FemStack, FemRunLoadsTheFemLibrary) {
  const fs::path out = bbm::test::fresh_dir("bbm_stack_fem_");
  const Traced t = traced("run " + kScene +
                          " --only fem --quiet --no-fem-cache --set fem.refinements=2 --out " +
                          out.string());
  EXPECT_LE(t.code, 1);
  EXPECT_TRUE(loads(t, "dynamically loaded by")) << t.loader.substr(0, 2000);
  EXPECT_TRUE(loads(t, "libbbm_fem.so"));
  EXPECT_TRUE(loads(t, "file=libdeal"));
}

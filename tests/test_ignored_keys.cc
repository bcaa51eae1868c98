// Nothing silently ignored (issue 26): a key the scene's solver, policy or packing does not use
// is warned about by name, with what would use it (cases/scene_validate.cc, unused_dem_keys); an unknown
// key stays an error; an `analytic` form whose assumptions the scene contradicts is refused as
// bad input naming the assumption (cases/analytic.h, analytic_contradiction).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cases/errors.h"
#include "cases/scene.h"
#include "test_util.h"

namespace bbm {
namespace {

namespace fs = std::filesystem;

int count_with(const std::vector<std::string>& w, const std::string& part) {
  int n = 0;
  for (const std::string& x : w) n += x.find(part) != std::string::npos;
  return n;
}

// The column file ends in its [dem] table, so keys appended land there.
Scene column_with(const std::string& dem_keys) {
  return parse_scene(test::kSmallColumnToml + dem_keys, "inline");
}

// The explicit solver's keys on a static solve: each named once, with what uses it.
TEST(IgnoredKeys, ExplicitKeysOnAStaticSolveAreWarnedByName) {
  EXPECT_TRUE(column_with("").warnings.empty());
  const Scene s = column_with("dt = 1e-6\nalpha = 10.0\nmax_steps = 5\nresidual_tol = 1e-3\n");
  ASSERT_EQ(s.warnings.size(), 4u);
  for (const char* k : {"dem.dt:", "dem.alpha:", "dem.max_steps:", "dem.residual_tol:"})
    EXPECT_EQ(count_with(s.warnings, k), 1) << k;
  EXPECT_EQ(count_with(s.warnings, "dem.solver = \"explicit\""), 4);
  // The same keys on an explicit run are used: no warning.
  EXPECT_TRUE(column_with("solver = \"explicit\"\ndt_factor = 0.5\nmax_steps = 5\n").warnings.empty());
}

// The static solver's choice under explicit dynamics, the centre discs' radius on a packing
// without them, and a lambda a policy supersedes.
TEST(IgnoredKeys, SolverPackingAndPolicyKeysAreWarned) {
  const Scene e = column_with("solver = \"explicit\"\nstatic_solver = \"direct\"\n");
  EXPECT_EQ(count_with(e.warnings, "dem.static_solver: not used by dem.solver = \"explicit\""), 1);
  const Scene r = column_with("small_radius = 0.3\n");
  EXPECT_EQ(count_with(r.warnings, "dem.small_radius: not used by dem.packing = \"square\""), 1);
  const Scene l = column_with("calibration = \"section\"\n");  // the file's lambda = 0.7
  EXPECT_EQ(count_with(l.warnings, "dem.lambda: superseded by dem.calibration = \"section\""), 1);
}

// An unknown key is still an error, nested or not (one line: file, key, reason).
TEST(IgnoredKeys, UnknownKeyStaysAnError) {
  try {
    column_with("dtt = 1e-6\n");
    ADD_FAILURE() << "dem.dtt accepted";
  } catch (const InputError& x) {
    EXPECT_EQ(x.key(), "dem.dtt");
    EXPECT_NE(std::string(x.what()).find("unknown key"), std::string::npos);
  }
}

// Through the CLI: the warning is one stderr line per key, the run succeeds (exit 0).
TEST(IgnoredKeys, CliPrintsTheWarningAndRuns) {
  const fs::path dir = test::fresh_dir("ignored_keys_cli");
  const std::string scene = (dir / "col.toml").string();
  std::ofstream(scene) << test::kSmallColumnToml << "dt = 1e-6\n[compare]\nrun_fem = false\n";
  const std::string err = (dir / "err").string();
  const int st = std::system((std::string(BBM_CLI) + " run " + scene + " --out " +
                              (dir / "out").string() + " >/dev/null 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0);
  const std::string e = test::slurp(err);
  EXPECT_NE(e.find("bbm: warning: t: dem.dt: not used by the static solve"), std::string::npos) << e;
}

// A beam clamped at both ends, 2 m x 0.5 m, 100 kN/m on top, with a replaceable analytic line.
std::string beam(const std::string& analytic, const std::string& supports,
                 const std::string& loads) {
  return "name = \"b\"\nanalytic = \"" + analytic +
         "\"\n[geometry]\nwidth = 2.0\nheight = 0.5\nthickness = 0.5\n[material]\nyoung = "
         "30e9\npoisson = 0.25\n[supports]\n" + supports + loads +
         "[dem]\npacking = \"square\"\nspacing = 0.05\nlambda = 0.7\n";
}

std::string refusal(const std::string& toml) {
  try {
    parse_scene(toml, "inline");
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "analytic");
    return e.what();
  }
  return "";
}

// Each form's assumptions: the cantilever form on a beam clamped at both ends under a top load
// (supports and load kind), the uniform-load form on a cantilever's end load (load kind), the cantilever form with a horizontal end load
// (load kind), the axial form on a beam (supports). Shipped scenes meet theirs (verify loads
// them all; the scenes below that meet them load).
TEST(IgnoredKeys, AnalyticFormsContradictedByTheSceneAreRefused) {
  const std::string both = "left = \"fixed\"\nright = \"fixed\"\n", left = "left = \"fixed\"\n";
  const std::string top = "[loads.top]\nline_load = [0.0, -100e3]\n";
  const std::string end = "[loads.right]\ntotal_force = [0.0, -100e3]\n";
  std::string w = refusal(beam("cantilever_end_load", both, top));
  EXPECT_NE(w.find("cantilever_end_load assumes supports: the left edge fixed and no other"),
            std::string::npos) << w;
  EXPECT_NE(w.find("supports.right is set"), std::string::npos) << w;
  EXPECT_NE(w.find("load kind: a vertical load on the right (free) end only (loads.top is set)"),
            std::string::npos) << w;
  w = refusal(beam("fixed_beam_uniform", left, end));
  EXPECT_NE(w.find("load kind: a uniform vertical load on the top edge only"), std::string::npos)
      << w;
  w = refusal(beam("cantilever_end_load", left,
                   "[loads.right]\ntotal_force = [10e3, -100e3]\n"));
  EXPECT_NE(w.find("horizontal component"), std::string::npos) << w;
  w = refusal(beam("axial", both, top));
  EXPECT_NE(w.find("axial assumes supports"), std::string::npos) << w;
  EXPECT_NO_THROW(parse_scene(beam("cantilever_end_load", left, end), "inline"));
  EXPECT_NO_THROW(parse_scene(beam("fixed_beam_uniform", both, top), "inline"));
}

// The CLI maps the refusal to exit 2 and one line naming file, key and reason.
TEST(IgnoredKeys, CliRefusesAContradictedAnalyticWithExit2) {
  const fs::path dir = test::fresh_dir("analytic_cli");
  const std::string scene = (dir / "b.toml").string();
  std::ofstream(scene) << beam("cantilever_end_load", "left = \"fixed\"\nright = \"fixed\"\n",
                               "[loads.top]\nline_load = [0.0, -100e3]\n");
  const std::string err = (dir / "err").string();
  const int st = std::system((std::string(BBM_CLI) + " run " + scene + " >/dev/null 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 2);
  const std::string e = test::slurp(err);
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1) << e;
  EXPECT_NE(e.find("b.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("analytic: cantilever_end_load assumes supports"), std::string::npos) << e;
}

}  // namespace
}  // namespace bbm

// The CLI as a user meets it: exit codes, one-line errors, files written whole.
#include <gtest/gtest.h>

#include <cmath>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sys/wait.h>
#include <unistd.h>

#include "dem/explicit.h"
#include "dense_spectrum.h"
#include "cli_util.h"

namespace fs = std::filesystem;

namespace {

using bbm::test::fresh_dir;
using bbm::test::slurp;
using bbm::test::cli;
using bbm::test::Outcome;

const std::string kCases = BBM_SOURCE_DIR "/cases";

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// Lines of stderr that are not warnings (warnings say where the DEM is out of its depth; they
// are not failures).
int error_lines(const std::string& s) {
  int n = 0;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) n += l.rfind("bbm: warning: ", 0) != 0;
  return n;
}

}  // namespace

TEST(Cli, HelpExitsZero) {
  EXPECT_EQ(cli("--help").code, 0);
  EXPECT_EQ(cli("run --help").code, 0);
}

TEST(Cli, MissingSceneFileIsOneLineExit2) {
  const Outcome r = cli("run /nonexistent/scene.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/scene.toml"), std::string::npos) << r.err;
}

TEST(Cli, BadSetIsOneLineExit2) {
  const Outcome r = cli("run " + kCases + "/fixed_beam.toml --set material.young=-1");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("material.young"), std::string::npos) << r.err;
  const Outcome s = cli("run " + kCases + "/fixed_beam.toml --set nonsense");
  EXPECT_EQ(s.code, 2);
  EXPECT_EQ(lines(s.err), 1) << s.err;
}

TEST(Cli, SpacingThatDoesNotDivideTheBodyIsExit2) {
  const Outcome r = cli("run " + kCases + "/fixed_beam.toml --set dem.spacing=0.07");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("dem.spacing"), std::string::npos) << r.err;
}

TEST(Cli, BadLambdasIsExit2) {
  const Outcome r = cli("calibrate " + kCases + "/axial_mesh1.toml --lambdas 1.0,x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--lambdas"), std::string::npos) << r.err;
}

// bbm transfer's subset options are checked before any solve: a bad value names the option.
TEST(Cli, TransferBadSubsetIsExit2) {
  for (const char* args : {"--packings hexagon", "--rows 10,x", "--rows 1", "--policies magic",
                           "--scenes fixed_beam,nope"}) {
    const Outcome r = cli(std::string("transfer ") + args);
    EXPECT_EQ(r.code, 2) << args;
    const std::string opt = std::string(args).substr(0, std::string(args).find(' '));
    EXPECT_NE(r.err.find(opt), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("DEM/FEM"), std::string::npos) << r.out;  // nothing solved
  }
}

// run --json writes the DESIGN.md shape; nothing but the final file is left behind.
TEST(Cli, RunWritesResultsJson) {
  const fs::path dir = fs::temp_directory_path() / ("bbm_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string json = (dir / "r.json").string();
  const Outcome r = cli("run " + kCases + "/fixed_beam.toml --quiet --json " + json);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["case"], "fixed_beam");
  for (const char* k : {"uy_max_mm", "sx_max_mpa", "sx_min_mpa", "txy_abs_mpa"})
    EXPECT_TRUE(j[0]["dem"]["metrics"][k].is_number()) << k;
  EXPECT_GT(j[0]["dem"]["particles"].get<int>(), 1000);
  EXPECT_GT(j[0]["dem"]["bonds"].get<int>(), 1000);
  EXPECT_TRUE(j[0]["dem"]["wall_s"].is_number());
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // no temporary left over
}

// calibrate --json: the shape, and mesh 1's exact law d/d_a = (10/11) / lambda gives
// b = -1, a = 10/11 and lambda* = 10/11 (derived by hand, PAPER_NOTES).
TEST(Cli, CalibrateJsonShapeAndMesh1Law) {
  const fs::path json = fs::temp_directory_path() / ("bbm_cal_" + std::to_string(::getpid()) +
                                                     ".json");
  const Outcome r = cli("calibrate " + kCases + "/axial_mesh1.toml --quiet --lambdas " +
                        "1.0,0.85,0.7,0.5 --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  for (const char* k : {"case", "packing", "lambdas", "ratios", "fit", "lambda_star_fit",
                        "lambda_star_root"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["fit"]["b"].get<double>(), -1.0, 1e-9);
  EXPECT_NEAR(j["fit"]["a"].get<double>(), 10.0 / 11.0, 1e-9);
  EXPECT_NEAR(j["fit"]["r2"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["lambda_star_fit"].get<double>(), 10.0 / 11.0, 1e-9);
  EXPECT_NEAR(j["lambda_star_root"].get<double>(), 10.0 / 11.0, 1e-8);
}

// calibrate --lattice: every policy's parameters and the lattice's constants. On mesh 1 (the
// square packing; E = 30 GPa, nu = 0.25) the closed forms give, per policy: E_x = E_b lambda,
// nu = 0 (paper: the scene's first lambda, column: the fitted one, both E_b = E); lattice and
// section lambda = (1 + nu)^(-1/2),
// E_b = E / lambda, so E_x = E and G = E / 2.5 (1e-9: exact); the block's E_x within 2e-3 of
// the closed form (the block test's tolerance, tests/test_homogenise.cc).
TEST(Cli, CalibrateLatticeReportsEveryPolicy) {
  const fs::path json = fs::temp_directory_path() / ("bbm_lat_" + std::to_string(::getpid()) +
                                                     ".json");
  const Outcome r = cli("calibrate " + kCases + "/axial_mesh1.toml --lattice --json " +
                        json.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("block 40 x 40"), std::string::npos);
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["policies"].size(), 4u);
  const double E = 30e9;
  for (const auto& p : j["policies"]) {
    const std::string name = p["policy"];
    const double lam = p["lambda"], Eb = p["bond_young"];
    if (name == "lattice" || name == "section") {
      EXPECT_NEAR(lam, 1.0 / std::sqrt(1.25), 1e-9);
      EXPECT_NEAR(p["lattice"]["Ex"].get<double>() / E, 1.0, 1e-9);
      EXPECT_NEAR(p["lattice"]["G"].get<double>() / E, 0.4, 1e-9);
    } else {
      EXPECT_DOUBLE_EQ(Eb, E);
    }
    EXPECT_NEAR(p["lattice"]["Ex"].get<double>(), Eb * lam, 1e-9 * Eb);
    EXPECT_NEAR(p["lattice"]["nu_xy"].get<double>(), 0.0, 1e-12);
    EXPECT_NEAR(p["block"]["Ex"].get<double>() / p["lattice"]["Ex"].get<double>(), 1.0, 2e-3);
  }
  fs::remove(json);
}

// The rest of the catalogue of bad invocations: each one line on stderr, exit code 2.
TEST(Cli, BadInvocationsAreOneLineExit2) {
  const fs::path dir = fs::temp_directory_path() / ("bbm_bad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "a_folder");
  std::ofstream(dir / "empty.toml").close();
  {
    std::ofstream bin(dir / "binary.toml", std::ios::binary);
    for (int k = 0; k < 256; ++k) bin.put(static_cast<char>((k * 37) % 256));
  }
  const std::string fb = kCases + "/fixed_beam.toml";
  const std::pair<std::string, std::string> cases[] = {
      {"run " + (dir / "a_folder").string(), "is a directory"},
      {"run " + (dir / "empty.toml").string(), "geometry: missing"},
      {"run " + (dir / "binary.toml").string(), "not valid TOML"},
      {"run " + fb + " --only dem --out /proc/no/such/folder", "cannot create the output folder"},
      {"run", "scene is required"},
      {"frobnicate", "command line"},
      {"run " + fb + " --threads 0", "--threads"},
      {"run " + fb + " --set dem.packing=voronoi", "dem.packing"},
      {"run " + fb + " --set material.poisson=nan", "material.poisson: must be a finite number"},
      {"run " + fb + " --set dem.spacing=1e-5", "dem.max_particles"},
      {"run " + fb + " --set dem.spacing=0.004 --set max_memory_mib=1000",
       "max_memory_mib: the DEM would need about"},
      {"calibrate " + fb, "calibrate needs two or more lambdas"},
      {"run " + fb + " --set dem.calibration=magic", "dem.calibration: unknown value"},
      {"calibrate " + fb + " --lambdas 1.0", "give two or more values"},
      {"run " + fb + " --only dem --json " + dir.string(),
       "--json: " + dir.string() + ": is a folder"},
      {"run " + fb + " --only dem --json /nonexistent/r.json",
       "its folder /nonexistent does not exist"},
      {"calibrate " + kCases + "/axial_mesh1.toml --lambdas 1,0.5 --json /proc/c.json",
       "--json: /proc/c.json: its folder is not writable"},
      {"verify --cases /nonexistent", "not a folder of scene files"},
      {"verify --cases " + (dir / "a_folder").string(), "holds no *.toml scene"},
  };
  for (const auto& [args, needle] : cases) {
    const Outcome r = cli(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  }
}

// An output folder that exists but cannot be written to is refused before the solve, in one
// line. Root writes anywhere, so as root the run drops every capability first (setpriv, from
// util-linux, which every Debian system has): the permission bits then hold for it too.
TEST(Cli, UnwritableOutputFolderIsOneLineExit2) {
  const fs::path dir = fresh_dir("bbm_ro_");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  std::string prefix;
  if (::geteuid() == 0) {
    if (!fs::exists("/usr/bin/setpriv")) GTEST_SKIP() << "root without setpriv";
    prefix = "/usr/bin/setpriv --inh-caps=-all --bounding-set=-all ";
  }
  const std::string outs[] = {dir.string(), (dir / "sub").string()};
  for (const std::string& out : outs) {
    const Outcome r =
        cli("run " + kCases + "/fixed_beam.toml --quiet --only dem --out " + out, prefix);
    EXPECT_EQ(r.code, 2) << out << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << out << ": " << r.err;
    EXPECT_NE(r.err.find(out), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("Permission denied"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::is_empty(dir));  // not even a temporary file or the probe
  fs::permissions(dir, fs::perms::owner_all);
  fs::remove_all(dir);
}

// A scene that lists several lambdas (a calibration series) is gated at the first one only:
// the gates' bounds are derived for it (mesh 1: d/d_a = (10/11)/lambda moves with lambda). The
// run passes, and the other lambdas report their gates as skipped, never as failed.
TEST(Cli, SeriesIsGatedAtTheFirstLambdaOnly) {
  const fs::path dir = fs::temp_directory_path() / ("bbm_series_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --quiet --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(dir / "results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_GE(j.size(), 2u);
  ASSERT_FALSE(j[0]["gates"].empty());
  for (const auto& g : j[0]["gates"]) EXPECT_EQ(g["pass"], true) << g.dump();
  for (size_t k = 1; k < j.size(); ++k) {
    EXPECT_NE(j[k]["dem"]["lambda"], j[0]["dem"]["lambda"]);
    for (const auto& g : j[k]["gates"]) {
      EXPECT_TRUE(g["pass"].is_null()) << g.dump();
      EXPECT_NE(g["note"].get<std::string>().find("first dem.lambda"), std::string::npos);
    }
  }
  fs::remove_all(dir);
}

// verify on a folder where one scene of two is bad: every scene is loaded before anything is
// solved, so the bad one is named in one line (file:line, key, reason), exit 2, and the output
// folder gets nothing (no report of the good scene that would pass for a complete result).
TEST(Cli, VerifyWithOneBadSceneWritesNothing) {
  const fs::path dir = fresh_dir("bbm_vbad_");
  fs::create_directories(dir / "cases");
  fs::copy_file(kCases + "/axial_mesh1.toml", dir / "cases" / "a_good.toml");
  {
    std::string text = slurp(kCases + "/cantilever.toml");
    const auto at = text.find("young = 30e9");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 12, "young = -1.0");
    std::ofstream(dir / "cases" / "z_bad.toml") << text;
  }
  const Outcome r =
      cli("verify --quiet --cases " + (dir / "cases").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("z_bad.toml:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("material.young: must be > 0"), std::string::npos) << r.err;
  EXPECT_TRUE(!fs::exists(dir / "out") || fs::is_empty(dir / "out"));
  fs::remove_all(dir);
}

// A FEM study cut short by a budget says so on the summary line (the user must not take an
// unconverged reference for a converged one), and tells it apart from running out of levels.
TEST(Cli, FemStoppedByTheBudgetSaysSo) {
  const std::string fb = kCases + "/fixed_beam.toml --only fem --set fem.tolerance=1e-9";
  const Outcome budget = cli("run " + fb + " --set max_memory_mib=300");
  EXPECT_LE(budget.code, 1) << budget.err;
  EXPECT_NE(budget.out.find("fem.tolerance not reached: stopped by the budget"),
            std::string::npos) << budget.out;
  const Outcome levels = cli("run " + fb + " --set fem.refinements=2");
  EXPECT_LE(levels.code, 1) << levels.err;
  EXPECT_NE(levels.out.find("fem.tolerance not reached by fem.refinements"), std::string::npos)
      << levels.out;
}

// Options before or after the scene; each --set takes one key=value and never the scene.
TEST(Cli, OptionsBeforeOrAfterTheScene) {
  const fs::path a = fresh_dir("bbm_order_a_"), b = fresh_dir("bbm_order_b_");
  const std::string fb = kCases + "/fixed_beam.toml";
  const Outcome before = cli("run --set dem.lambda=0.8 --only dem --quiet --out " + a.string() +
                             " " + fb);
  const Outcome after = cli("run " + fb + " --set dem.lambda=0.8 --only dem --quiet --out " +
                            b.string());
  ASSERT_EQ(before.code, 0) << before.err;
  ASSERT_EQ(after.code, 0) << after.err;
  const auto ja = nlohmann::json::parse(slurp(a / "results.json"));
  const auto jb = nlohmann::json::parse(slurp(b / "results.json"));
  EXPECT_EQ(ja[0]["dem"]["lambda"], 0.8);
  EXPECT_EQ(ja[0]["dem"]["metrics"], jb[0]["dem"]["metrics"]);
}

TEST(Cli, VersionAndHelpExitZero) {
  const Outcome v = cli("--version");
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_EQ(v.out.rfind("bbm ", 0), 0u) << v.out;
  const Outcome h = cli("help");
  EXPECT_EQ(h.code, 0) << h.err;
  for (const char* c : {"run", "calibrate", "verify"})
    EXPECT_NE(h.out.find(c), std::string::npos) << h.out;
  const Outcome hr = cli("help run");
  EXPECT_EQ(hr.code, 0);
  EXPECT_NE(hr.out.find("--frame-every"), std::string::npos) << hr.out;
  const Outcome bad = cli("help frobnicate");
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
}

// A frame count beyond the budget is refused before anything runs, with the estimate; a static
// solve says --frame-every is ignored and runs.
TEST(Cli, FrameBudgetAndStaticFrames) {
  const fs::path dir = fresh_dir("bbm_frames_");
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --set dem.solver=explicit "
                        "--set dem.lambda=1.0 --frame-every 1 --only dem --out " + dir.string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex("--frame-every: 1: would write about [0-9]+ "
                                                  "frames \\(about [0-9]+ MiB\\)")))
      << r.err;
  EXPECT_TRUE(fs::is_empty(dir));
  const Outcome ok = cli("run " + kCases + "/axial_mesh1.toml --set dem.solver=explicit "
                         "--set dem.lambda=1.0 --frame-every 1 --max-frames 5000 --only dem "
                         "--quiet --out " + dir.string());
  // Exit 1, not for the frames: the column's derived 1e-9 gate cannot be judged on the explicit
  // run's wider error bar (Cli.GateOnABoundedValueStraddlingItsBandCannotBeJudged).
  EXPECT_EQ(ok.code, 1) << ok.err;
  EXPECT_NE(ok.err.find("cannot be judged"), std::string::npos) << ok.err;
  const Outcome st = cli("run " + kCases + "/fixed_beam.toml --frame-every 10 --only dem "
                         "--quiet --out " + dir.string());
  EXPECT_EQ(st.code, 0) << st.err;
  EXPECT_NE(st.err.find("--frame-every is ignored: dem.solver = \"static\""), std::string::npos)
      << st.err;
  // The static run replaced the explicit run's frames: one run's files per folder.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("axial"), std::string::npos) << e.path();
}

// Outputs never clobber: run and verify default to their own folders beside this bbm (from any
// working directory), a second run removes what the first wrote and nothing else.
TEST(Cli, OutputsNeverClobber) {
  const fs::path build = fs::path(BBM_CLI).parent_path().parent_path();
  const fs::path elsewhere = fresh_dir("bbm_cwd_");
  const std::string in_cwd = "cd " + elsewhere.string() + " && ";
  const Outcome r = cli("run " + kCases + "/cantilever.toml --quiet --only dem", in_cwd);
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path run_dir = build / "run" / "cantilever";
  EXPECT_TRUE(fs::exists(run_dir / "dem_cantilever.vtp"));
  EXPECT_TRUE(fs::is_empty(elsewhere)) << "nothing written in the working directory";
  // A user's own file in the folder survives; the previous run's files do not.
  std::ofstream(run_dir / "my_notes.txt") << "mine\n";
  const Outcome f = cli("run " + kCases + "/cantilever.toml --quiet --only fem "
                        "--set fem.refinements=2", in_cwd);
  EXPECT_LE(f.code, 1) << f.err;
  EXPECT_FALSE(fs::exists(run_dir / "dem_cantilever.vtp")) << "stale DEM file left";
  EXPECT_TRUE(fs::exists(run_dir / "fem_cantilever.vtu"));
  EXPECT_TRUE(fs::exists(run_dir / "my_notes.txt"));
  const auto j = nlohmann::json::parse(slurp(run_dir / "results.json"));
  std::set<std::string> listed{"results.json", "results.csv", "report.md", "my_notes.txt"};
  for (const auto& x : j[0]["files"]) listed.insert(x.get<std::string>());
  for (const auto& e : fs::directory_iterator(run_dir))
    EXPECT_TRUE(listed.count(e.path().filename().string())) << e.path();
  // verify from elsewhere finds the cases of this source tree (a folder of one scene here, to
  // stay fast, passed relative to the working directory).
  fs::create_directories(elsewhere / "mine");
  fs::copy_file(kCases + "/axial_mesh1.toml", elsewhere / "mine" / "axial_mesh1.toml");
  const Outcome v = cli("verify --quiet --cases mine --out v", in_cwd);
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_TRUE(fs::exists(elsewhere / "v" / "report.md"));
  EXPECT_TRUE(fs::exists(run_dir / "report.md")) << "verify touched run's folder";
  fs::remove_all(run_dir);
}

// --only fem answers the same questions at the same places as a combined run: the same metric
// names carry the same numbers; gates that need the DEM are skipped and say why.
TEST(Cli, OnlyFemIsTheCombinedRunsFem) {
  const fs::path a = fresh_dir("bbm_fem_a_"), b = fresh_dir("bbm_fem_b_");
  const std::string fb = kCases + "/fixed_beam.toml --quiet --set fem.refinements=3 --out ";
  ASSERT_LE(cli("run " + fb + a.string()).code, 1);
  ASSERT_LE(cli("run --only fem " + fb + b.string()).code, 1);
  const auto ja = nlohmann::json::parse(slurp(a / "results.json"))[0];
  const auto jb = nlohmann::json::parse(slurp(b / "results.json"))[0];
  for (const char* k : {"sx_max_mpa", "v_quarter_kn", "uy_max_mm", "field_sx_max_mpa"})
    EXPECT_EQ(ja["fem"]["metrics"][k]["value"], jb["fem"]["metrics"][k]["value"]) << k;
  EXPECT_TRUE(jb["dem"].is_null());
  for (const auto& g : jb["gates"]) {
    if (g["on"] == "fem_analytic_ratio") {
      EXPECT_TRUE(g["pass"].is_boolean()) << g.dump();
    } else {
      EXPECT_EQ(g["note"], "DEM not run (--only fem)") << g.dump();
    }
  }
  const std::string md = slurp(b / "report.md");
  EXPECT_NE(md.find("| u_y at midspan | mm |"), std::string::npos) << md;
  EXPECT_NE(slurp(b / "results.csv").find("fixed_beam,0.715,sx_max_mpa,,"), std::string::npos);
}

// A lambda series: one FEM study for all, the gated (first) lambda's files named as verify
// names them and bundled in the .vtm.
TEST(Cli, LambdaSeriesNamesAndBundles) {
  const fs::path dir = fresh_dir("bbm_series_names_");
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --quiet --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "dem_axial_mesh1.vtp"));
  EXPECT_TRUE(fs::exists(dir / "dem_axial_mesh1_lambda0.850.vtp"));
  EXPECT_FALSE(fs::exists(dir / "dem_axial_mesh1_lambda1.000.vtp"));
  EXPECT_NE(slurp(dir / "axial_mesh1.vtm").find("file=\"dem_axial_mesh1.vtp\""), std::string::npos);
  const auto j = nlohmann::json::parse(slurp(dir / "results.json"));
  ASSERT_GE(j.size(), 2u);
  // One study: every lambda reports the same FEM, to the bit, and its wall time once measured.
  EXPECT_EQ(j[0]["fem"]["metrics"], j[1]["fem"]["metrics"]);
  EXPECT_EQ(j[0]["fem"]["wall_s"], j[1]["fem"]["wall_s"]);
}

// An explicit run stopped at dem.max_steps short of dem.residual_tol is a failed solve: exit 3,
// one line on stderr naming the case, the residual reached, the steps and what to change, and
// the run is marked in report.md and results.json (both written in full).
TEST(Cli, UnconvergedExplicitRunExits3AndIsMarked) {
  const fs::path dir = fresh_dir("bbm_unconv_");
  const Outcome r = cli("run " + kCases + "/fixed_beam.toml --quiet --only dem --set "
                        "dem.solver=explicit --set dem.max_steps=100 --out " + dir.string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  for (const char* part : {"fixed_beam", "dem.max_steps = 100", "relative residual",
                           "raise dem.max_steps"})
    EXPECT_NE(r.err.find(part), std::string::npos) << part << " in " << r.err;
  std::ifstream in(dir / "results.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j[0]["dem"]["status"], "failed");
  EXPECT_EQ(j[0]["dem"]["explicit"]["outcome"], "max_steps");
  EXPECT_EQ(j[0]["dem"]["verdicts"]["uy_max_mm"]["status"], "not_converged");
  EXPECT_NE(slurp(dir / "report.md").find("**DEM run failed** (exit 3)"), std::string::npos);
  fs::remove_all(dir);
}

// verify fails on a failed DEM run too (exit 3), after writing its report with the case marked.
TEST(Cli, VerifyFailsOnAnUnconvergedExplicitRun) {
  const fs::path dir = fresh_dir("bbm_vunconv_");
  fs::create_directories(dir / "cases");
  std::string text = slurp(kCases + "/cantilever.toml");
  const auto at = text.find("lambda = 0.715");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "solver = \"explicit\"\nmax_steps = 2000\n");
  // The scene has no [compare] table: one at the end (after the gates' array of tables).
  ASSERT_EQ(text.find("[compare]\n"), std::string::npos);
  text += "\n[compare]\nrun_fem = false\n";
  std::ofstream(dir / "cases" / "c.toml") << text;
  const Outcome r = cli("verify --quiet --cases " + (dir / "cases").string() + " --out " +
                        (dir / "out").string());
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(slurp(dir / "out" / "report.md").find("**DEM run failed**"), std::string::npos);
  fs::remove_all(dir);
}

// A slowly growing printed-scheme run (mass damping only, beta = 0, dem.dt = 1.05 dt_crit: a
// growth of about 5e-4 per step) is a failed solve too: exit 3, one line naming the slow growth
// and the predicted amplification. dt_crit is computed here from the same model and spectrum
// the run computes (both deterministic).
TEST(Cli, SlowlyGrowingPrintedRunExits3) {
  const fs::path dir = fresh_dir("bbm_slow_");
  const std::string scene =
      "name = \"block\"\n[geometry]\nwidth = 1.0\nheight = 1.0\nthickness = 1.0\n"
      "[material]\nyoung = 30e9\npoisson = 0.25\n[supports]\nbottom = \"fixed\"\n"
      "[loads.top]\ntotal_force = [1e6, -1e6]\n"
      "[dem]\npacking = \"square\"\nspacing = 0.25\nlambda = 0.7\nsolver = \"explicit\"\n"
      "integrator = \"printed\"\nbeta = 0.0\n";
  std::ofstream(dir / "block.toml") << scene;
  const bbm::Scene s = bbm::parse_scene(scene, "block.toml");
  const bbm::dem::Model m = bbm::dem::build_model(s, 0.7);
  const bbm::dem::Spectrum sp = bbm::dem::estimate_spectrum(m);
  const bbm::dem::Damping d =
      bbm::dem::scene_damping(s, bbm::dem::Integrator::printed_eq2_4, sp);
  // 1.05 times the true critical step (dense eigensolve): since issue 13 the run's dt_crit comes
  // from a proven upper bound on omega_max, so 1.05 of it can be stable; the message then names
  // dt / dt_crit as a number a little above 1.05.
  const bbm::test::Dense exact = bbm::test::dense_spectrum(m);
  const double dt_crit = bbm::dem::critical_dt(bbm::dem::Integrator::printed_eq2_4, d,
                                               exact.omega_min, exact.omega_max);
  char dt[64];
  std::snprintf(dt, sizeof dt, "%.17g", 1.05 * dt_crit);
  const Outcome r = cli("run " + (dir / "block.toml").string() + " --quiet --only dem --set "
                        "dem.dt=" + dt + " --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_EQ(error_lines(r.err), 1) << r.err;
  for (const char* part : {"block", "slow growth", " dt_crit", "predicted amplification"})
    EXPECT_NE(r.err.find(part), std::string::npos) << part << " in " << r.err;
  std::ifstream in(dir / "out" / "results.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j[0]["dem"]["explicit"]["outcome"], "unstable");
  fs::remove_all(dir);
}

// Where the DEM is out of its depth it says so, one line on stderr and in the report, and the
// run still succeeds: 3 particle rows across the fixed beam's depth (square packing, spacing
// 0.5 m: rows at y = 0, 0.5, 1), and lambda = 1 (bonds as deep as long). Not under --quiet,
// which prints errors only (tests/test_messages.cc).
TEST(Cli, WarningsForFewRowsAndDeepBondsAreNotFailures) {
  const fs::path dir = fresh_dir("bbm_warn_");
  const Outcome rows = cli("run " + kCases + "/fixed_beam.toml --only dem --set "
                           "dem.packing=square --set dem.spacing=0.5 --out " + dir.string());
  EXPECT_EQ(rows.code, 0) << rows.err;
  EXPECT_EQ(lines(rows.err), 1) << rows.err;
  EXPECT_EQ(rows.err.rfind("bbm: warning: fixed_beam: only 3 particle rows across", 0), 0u)
      << rows.err;
  EXPECT_NE(slurp(dir / "report.md").find("**Warning**: only 3 particle rows"), std::string::npos);
  const Outcome deep = cli("run " + kCases + "/fixed_beam.toml --only dem --set "
                           "dem.lambda=1.0 --out " + dir.string());
  EXPECT_EQ(deep.code, 0) << deep.err;
  EXPECT_EQ(lines(deep.err), 1) << deep.err;
  EXPECT_NE(deep.err.find("as deep as long"), std::string::npos) << deep.err;
  std::ifstream in(dir / "results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j[0]["warnings"].size(), 1u);
  fs::remove_all(dir);
}

// A gate on a value with an error bound: it passes only if the whole interval lies inside the
// bounds and fails only if none of it does. The explicit column's d/d_a is converged within its
// bound (about 1e-6 of the value), far wider than the derived gate's 1e-9 band around the exact
// (10/11)/lambda: the gate cannot be judged, says why, and the run exits 1 (issue 25: the scene
// asked a question the run cannot answer), with one line naming the gate.
TEST(Cli, GateOnABoundedValueStraddlingItsBandCannotBeJudged) {
  const fs::path dir = fresh_dir("bbm_straddle_");
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --set dem.solver=explicit "
                        "--set dem.lambda=1.0 --only dem --quiet --out " + dir.string());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("axial_mesh1: gate uy_top_mean_mm (analytic_ratio) cannot be judged"),
            std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(slurp(dir / "results.json"));
  const auto& g = j[0]["gates"][0];
  EXPECT_EQ(g["on"], "analytic_ratio");
  EXPECT_TRUE(g["pass"].is_null()) << g.dump();
  EXPECT_NE(g["note"].get<std::string>().find("straddles a bound"), std::string::npos) << g.dump();
  EXPECT_EQ(g["judged"], false) << g.dump();
  EXPECT_EQ(j[0]["dem"]["verdicts"]["uy_top_mean_mm"]["status"], "converged");
  fs::remove_all(dir);
}

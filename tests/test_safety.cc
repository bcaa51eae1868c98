// Safe with any input and through any crash (issue 23): a scene name is never a path, parsing
// is bounded, caches cannot lie, outputs are replaced whole and locked, and the extremes get
// honest messages. Every test here is a row of DEVELOPERS.md's "Safety probes" table.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <zlib.h>

#include "cases/scene.h"
#include "cases/scene_limits.h"
#include "dem/policy.h"
#include "cli_util.h"

namespace fs = std::filesystem;

namespace {

using bbm::test::fresh_dir;
using bbm::test::slurp;
using bbm::test::cli;
using bbm::test::Outcome;

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string small_column(const std::string& name_line) {
  std::string t = bbm::test::kSmallColumnToml;
  t.replace(t.find("name = \"t\""), 10, name_line);
  return t;
}

// Every file below `dir` with its bytes: a folder's whole state.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return m;
}

const std::string kCases = BBM_SOURCE_DIR "/cases";

}  // namespace

// --- 1. A scene name is a name, not a path --------------------------------------------------

TEST(Safety, SceneNameRuleAcceptsNamesAndRefusesPaths) {
  for (const char* ok : {"fixed_beam", "a.b-c_1", "X", "beam.v2"})
    EXPECT_EQ(bbm::scene_name_problem(ok), "") << ok;
  for (const std::string& bad :
       {std::string(""), std::string("."), std::string(".."), std::string("../verify"),
        std::string("/tmp/x"), std::string("a/b"), std::string("a,b\nc"), std::string(".hidden"),
        std::string(101, 'a'), std::string("a b"), std::string("dem_../../fem_../..")})
    EXPECT_NE(bbm::scene_name_problem(bad), "") << bad;
}

// Each hostile name is refused when the scene is read (exit 2, one line naming the file and
// the key), and the folder it pointed at keeps every file.
TEST(Safety, HostileSceneNamesAreBadInputAndTouchNothing) {
  const fs::path dir = fresh_dir("bbm_safety_names_");
  const fs::path victim = dir / "victim";
  fs::create_directories(victim);
  write(victim / "keep.txt", "mine");
  write(victim / "results.json", "[{\"files\": [\"keep.txt\"]}]");
  const auto before = snapshot(dir);
  for (const std::string& name : std::vector<std::string>{
       "\"../verify\"", "\"" + victim.string() + "\"", "\"\"", "\".\"", "\"..\"",
        "\"a,b\\nc\"", "\"" + std::string(300, 'n') + "\"",
        "\"../../../../tmp/x/dem_../../fem_../..\""}) {
    const fs::path scene = dir / "s.toml";
    write(scene, small_column("name = " + name));
    const Outcome r = cli("run " + scene.string() + " --only dem --quiet");
    EXPECT_EQ(r.code, 2) << name << ": " << r.err;
    EXPECT_NE(r.err.find(scene.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("name"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    fs::remove(scene);
  }
  EXPECT_EQ(snapshot(dir), before);
}

// A manifest that lists paths outside its folder deletes none of them.
TEST(Safety, ManifestNeverReachesOutsideTheFolder) {
  const fs::path dir = fresh_dir("bbm_safety_manifest_");
  const fs::path out = dir / "out", outside = dir / "outside.txt";
  fs::create_directories(out);
  write(outside, "mine");
  write(out / "results.json", "[{\"files\": [\"../outside.txt\", \"" + outside.string() +
                                  "\", \"..\", \".\"]}]");
  const fs::path scene = dir / "s.toml";
  write(scene, bbm::test::kSmallColumnToml);
  ASSERT_EQ(cli("run " + scene.string() + " --only dem --quiet --out " + out.string()).code, 0);
  EXPECT_EQ(slurp(outside), "mine");
}

// --- 2. Bounded parsing ----------------------------------------------------------------------

TEST(Safety, DeepHeadersKeysAndNestingAreRefusedBeforeTheParser) {
  const fs::path dir = fresh_dir("bbm_safety_parse_");
  std::string header = "[a";
  for (int k = 0; k < 35000; ++k) header += ".a";
  std::string dotted = "x";
  for (int k = 0; k < 35000; ++k) dotted += ".x";
  std::string nested = "v = " + std::string(10000, '[') + std::string(10000, ']');
  const std::vector<std::pair<std::string, std::string>> bad{
      {bbm::test::kSmallColumnToml + header + "]\n", "dotted parts"},
      {bbm::test::kSmallColumnToml + dotted + " = 1\n", "dotted parts"},
      {bbm::test::kSmallColumnToml + nested + "\n", "nest deeper"},
  };
  for (const auto& [text, says] : bad) {
    write(dir / "s.toml", text);
    const Outcome r = cli("run " + (dir / "s.toml").string() + " --only dem --quiet");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
  }
  // The scan knows strings, comments and values: dots there are no key parts.
  std::string many(2000, '.');
  const std::string fine = small_column("name = \"t\"\ndescription = \"" + many + "\"\n# " + many +
                                        "\n\"a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r\" = 1");
  write(dir / "ok.toml", fine);
  const Outcome r = cli("run " + (dir / "ok.toml").string() + " --only dem --quiet --out " +
                        (dir / "o").string());
  // The quoted key is one part, and unknown: the parser's own message, not the limit's.
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("dotted parts"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown key"), std::string::npos) << r.err;
}

TEST(Safety, ScenesAboveTheSizeLimitAreRefusedWithoutReadingThemWhole) {
  const fs::path dir = fresh_dir("bbm_safety_size_");
  write(dir / "big.toml", bbm::test::kSmallColumnToml + "# " + std::string(2u << 20, 'x') + "\n");
  Outcome r = cli("run " + (dir / "big.toml").string() + " --only dem --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("larger than 1048576 bytes"), std::string::npos) << r.err;
  r = cli("run /dev/zero --only dem --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("larger than 1048576 bytes"), std::string::npos) << r.err;
  std::string key = "dem";
  for (int k = 0; k < 100; ++k) key += ".x";
  r = cli("run " + kCases + "/axial_mesh1.toml --only dem --quiet --set " + key + "=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--set"), std::string::npos) << r.err;
}

// --- 5. Honest messages at the extremes --------------------------------------------------------

TEST(Safety, OverflowingInputsAreBadInputNamingTheLimit) {
  const std::string col = kCases + "/axial_mesh1.toml --only dem --quiet";
  Outcome r = cli("run " + col + " --set material.young=1e308");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("material.young"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1e100"), std::string::npos) << r.err;
  r = cli("run " + col + " --set 'loads.top.total_force=[0.0, -1e308]'");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("loads.top"), std::string::npos) << r.err;
}

// dt = 1e-30 s needs about ln(tol) / (alpha dt) ~ 1e27 steps: refused before the first step,
// in well under the 117 s it once ran.
TEST(Safety, AnExplicitRunThatCannotSettleIsRefusedBeforeItStarts) {
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --only dem --quiet --set "
                        "dem.solver=explicit --set dem.dt=1e-30");
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("dem.dt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("to settle to dem.residual_tol"), std::string::npos) << r.err;
  EXPECT_LT(s, 60.0);
}

// A write that fails names the OS reason and exits 4. The file-size limit (ulimit -f, with
// SIGXFSZ ignored so that write() returns EFBIG) makes any machine's disk "full" for one run.
TEST(Safety, AFailedWriteNamesTheOsReasonAndExits4) {
  const fs::path dir = fresh_dir("bbm_safety_full_");
  const Outcome r = cli("run " + kCases + "/axial_mesh1.toml --only dem --quiet --out " +
                            (dir / "o").string(),
                        "trap '' XFSZ; ulimit -f 8; exec ");
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// Atomic, locked outputs (issue 23, item 4): a killed run leaves the previous outputs whole and
// no stray files once the next run has been; two runs into one folder never interleave; two
// cases of one name in a verify are refused before solving.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "cli_util.h"

namespace fs = std::filesystem;

namespace {

using bbm::test::fresh_dir;
using bbm::test::slurp;
using bbm::test::spawn_bbm;
using bbm::test::wait_for;

// Every file below `dir` (staging folders included) with its bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return m;
}

// What a run leaves beside its outputs: the lock file, never a staging folder or a temporary.
void expect_no_strays(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    EXPECT_EQ(rel.find(".bbm-staging."), std::string::npos) << rel;
    EXPECT_EQ(rel.find(".tmp."), std::string::npos) << rel;
  }
}

const std::string kScene = BBM_SOURCE_DIR "/cases/fixed_beam_s025.toml";

std::vector<std::string> run_args(const fs::path& out, const std::string& spacing) {
  return {"run", kScene, "--quiet", "--only", "dem", "--set", "dem.spacing=" + spacing,
          "--set", "dem.solver=explicit", "--frame-every", "400", "--out", out.string()};
}

}  // namespace

// kill -9 at several points of a run (the solve, the frames, the reports): the folder then holds
// exactly the previous run's files and the user's own; the next run removes what the dead one
// staged and leaves no stray file.
TEST(SafeOutputs, KilledRunsLeaveThePreviousOutputsWhole) {
  const fs::path dir = fresh_dir("bbm_safe_kill_"), out = dir / "out";
  // 0, or 1 where a gate cannot be judged on the DEM alone: the files are whole either way.
  ASSERT_LE(wait_for(spawn_bbm(run_args(out, "0.25"))), 1);
  std::ofstream(out / "my_notes.txt") << "mine";
  const auto before = snapshot(out);
  int killed = 0;
  for (int ms : {30, 100, 250, 450, 700, 900}) {
    const pid_t pid = spawn_bbm(run_args(out, "0.05"));  // about a second here
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!WIFSIGNALED(status)) continue;  // it finished first: not a kill
    ++killed;
    auto now = snapshot(out);
    for (auto it = now.begin(); it != now.end();)  // the dead run's staging folder and lock
      it = it->first.find(".bbm-") != std::string::npos ? now.erase(it) : std::next(it);
    auto was = before;
    for (auto it = was.begin(); it != was.end();)
      it = it->first.find(".bbm-") != std::string::npos ? was.erase(it) : std::next(it);
    EXPECT_EQ(now, was) << "killed after " << ms << " ms";
  }
  EXPECT_GE(killed, 3) << "the runs finished before they could be killed";
  ASSERT_LE(wait_for(spawn_bbm(run_args(out, "0.125"))), 1);
  expect_no_strays(out);
  EXPECT_NE(slurp(out / "results.json"), before.at("results.json"));  // the new run landed
  EXPECT_EQ(slurp(out / "my_notes.txt"), "mine");
}

// Two runs into one folder at once, of different particle sizes: whichever finishes last, the
// folder's results.json, report and particles are all of one run.
TEST(SafeOutputs, TwoConcurrentRunsIntoOneFolderDoNotInterleave) {
  const fs::path dir = fresh_dir("bbm_safe_two_"), out = dir / "out";
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::string> a = run_args(out, "0.25"), b = run_args(out, "0.125");
    a.erase(a.begin() + 7, a.begin() + 11);  // static solves: fast, so the two overlap
    b.erase(b.begin() + 7, b.begin() + 11);
    const pid_t pa = spawn_bbm(a), pb = spawn_bbm(b);
    ASSERT_LE(wait_for(pa), 1);
    ASSERT_LE(wait_for(pb), 1);
    nlohmann::json j;
    std::ifstream(out / "results.json") >> j;
    const long particles = j[0]["dem"]["particles"].get<long>();
    const std::string vtp = slurp(out / "dem_fixed_beam_s025.vtp");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(vtp, m, std::regex("NumberOfPolys=\"([0-9]+)\"")));
    EXPECT_EQ(std::stol(m[1]), particles) << "trial " << trial;
    // The report and the CSV carry the same run's deflection (the two sizes' differ in the
    // second digit: 0.38 and 0.36 mm).
    const double uy = j[0]["dem"]["metrics"]["uy_max_mm"].get<double>();
    char row[64];
    std::snprintf(row, sizeof row, "| u_y,max | mm | - | %.4f (exact)", uy);
    EXPECT_NE(slurp(out / "report.md").find(row), std::string::npos) << "trial " << trial;
    std::snprintf(row, sizeof row, "uy_max_mm,%.10g,", uy);
    EXPECT_NE(slurp(out / "results.csv").find(row), std::string::npos) << "trial " << trial;
    expect_no_strays(out);
  }
}

// Two scenes of one name in a verify would write the same files: refused before any solve,
// naming both files, and nothing written.
TEST(SafeOutputs, TwoCasesOfOneNameInAVerifyAreRefused) {
  const fs::path dir = fresh_dir("bbm_safe_name_"), cases = dir / "cases", out = dir / "out";
  fs::create_directories(cases);
  std::ofstream(cases / "a.toml") << bbm::test::kSmallColumnToml;
  std::ofstream(cases / "b.toml") << bbm::test::kSmallColumnToml;
  const std::string cmd = std::string(BBM_CLI) + " verify --quiet --cases " + cases.string() +
                          " --out " + out.string() + " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string err = slurp(dir / "err");
  EXPECT_NE(err.find("a.toml"), std::string::npos) << err;
  EXPECT_NE(err.find("b.toml"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

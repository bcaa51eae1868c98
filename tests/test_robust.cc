// Robustness: determinism of results, and output that is never half written.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// results.json without what must differ between runs: wall times (every key ending in
// "wall_s"), and the output folder in file paths.
nlohmann::json without_times(nlohmann::json j, const std::string& folder) {
  if (j.is_object()) {
    nlohmann::json kept = nlohmann::json::object();
    for (auto& [k, v] : j.items()) {
      const bool wall = k.size() >= 6 && k.compare(k.size() - 6, 6, "wall_s") == 0;
      if (!wall) kept[k] = without_times(v, folder);
    }
    j = kept;
  } else if (j.is_array()) {
    for (auto& v : j) v = without_times(v, folder);
  } else if (j.is_string()) {
    std::string t = j.get<std::string>();
    for (auto at = t.find(folder); at != std::string::npos; at = t.find(folder))
      t.replace(at, folder.size(), "OUT");
    j = t;
  }
  return j;
}

std::vector<std::string> shipped_cases() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(BBM_SOURCE_DIR "/cases"))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

struct CaseRun {
  nlohmann::json results;
  std::map<std::string, std::string> vtk;  // file name -> bytes
};

CaseRun run_case(const std::string& name, int threads, const std::string& tag,
                 const std::string& extra = "") {
  const fs::path dir = fs::temp_directory_path() /
                       ("bbm_rep_" + name + "_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(BBM_CLI) + " run " + BBM_SOURCE_DIR "/cases/" + name +
                          ".toml --quiet --threads " + std::to_string(threads) + " --out " +
                          dir.string() + " " + extra;
  const int rc = std::system(cmd.c_str());
  // 0, or 1 when a gate fails (the files are whole either way; the gates are verify's job).
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) <= 1) << cmd;
  CaseRun r;
  std::ifstream in(dir / "results.json");
  r.results = without_times(nlohmann::json::parse(in), dir.string());
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".vtp" || ext == ".vtu" || ext == ".vtm" || ext == ".pvtu")
      r.vtk[e.path().filename().string()] = slurp(e.path());
  }
  fs::remove_all(dir);
  return r;
}

// The first few differences of two results.json, as JSON patch paths (not the whole files).
std::string differences(const nlohmann::json& a, const nlohmann::json& b) {
  const nlohmann::json d = nlohmann::json::diff(a, b);
  std::string out;
  for (size_t k = 0; k < std::min<size_t>(d.size(), 5); ++k) out += d[k].dump() + "\n";
  return out + std::to_string(d.size()) + " difference(s)";
}

void expect_same(const CaseRun& a, const CaseRun& b, const std::string& what) {
  ASSERT_FALSE(a.vtk.empty());
  EXPECT_TRUE(a.results == b.results) << what << ":\n" << differences(a.results, b.results);
  for (const auto& [file, bytes] : a.vtk) {
    ASSERT_TRUE(b.vtk.count(file)) << file << " missing: " << what;
    EXPECT_TRUE(bytes == b.vtk.at(file)) << file << " differs: " << what;
  }
}

class EveryShippedCase : public ::testing::TestWithParam<std::string> {};

}  // namespace

// Every shipped case, run twice on one thread and once on two: results.json identical in every
// value but the wall times, and every VTK file byte for byte. Exact equality is the claim (no
// tolerance): nothing in either solver may depend on timing, thread count or memory layout.
TEST_P(EveryShippedCase, IsBitwiseReproducibleOnOneAndTwoThreads) {
  const CaseRun a = run_case(GetParam(), 1, "a");
  expect_same(a, run_case(GetParam(), 1, "b"), "two runs on one thread");
  expect_same(a, run_case(GetParam(), 2, "c"), "one thread and two threads");
}
INSTANTIATE_TEST_SUITE_P(Robust, EveryShippedCase, ::testing::ValuesIn(shipped_cases()),
                         [](const auto& info) { return info.param; });

// The explicit solver (the only threaded part) on one and two threads: the slab-ordered kernel
// sums every particle's bond forces in one order whatever the thread count.
TEST(Robust, ExplicitRunIsBitwiseTheSameOnOneAndTwoThreads) {
  const std::string ex = "--set dem.solver=explicit --set fem.refinements=2";
  expect_same(run_case("fixed_beam", 1, "e1", ex), run_case("fixed_beam", 2, "e2", ex),
              "explicit on one and two threads");
}

// A run killed midway leaves no results.json and no VTK file under its final name that is not
// complete: everything is written to a temporary name and renamed.
TEST(Robust, KilledRunLeavesNoHalfWrittenResult) {
  const fs::path dir = fs::temp_directory_path() / ("bbm_kill_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out = dir.string();
  std::vector<std::string> args{BBM_CLI, "run", BBM_SOURCE_DIR "/cases/fixed_beam_s025.toml",
                                "--quiet", "--set", "dem.solver=explicit", "--out", out,
                                "--frame-every", "200"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, BBM_CLI, nullptr, nullptr, argv.data(), environ), 0);
  // Wait until the first frame is in place, then kill hard.
  for (int k = 0; k < 300; ++k) {
    bool any = false;
    for (const auto& e : fs::directory_iterator(dir)) any |= e.path().extension() == ".vtp";
    if (any) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";
  EXPECT_FALSE(fs::exists(dir / "results.json"));
  EXPECT_FALSE(fs::exists(dir / "results.csv"));
  // Every .vtp under its final name is complete XML (ends with the closing tag).
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".vtp") continue;
    std::ifstream in(e.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.rfind("</VTKFile>"), std::string::npos) << e.path();
  }
}

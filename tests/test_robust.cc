// Robustness: determinism of results, and output that is never half written.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

namespace fs = std::filesystem;

namespace {

nlohmann::json run_json(const std::string& args, const std::string& tag) {
  const fs::path json =
      fs::temp_directory_path() / ("bbm_det_" + tag + std::to_string(::getpid()) + ".json");
  const std::string cmd = std::string(BBM_CLI) + " run " + args + " --quiet --json " + json.string();
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(rc == 0 || WEXITSTATUS(rc) == 1) << cmd;  // 1: a gate failed, the JSON is whole
  std::ifstream in(json);
  return nlohmann::json::parse(in);
}

// Metric values only (wall times differ from run to run).
nlohmann::json values(const nlohmann::json& j) {
  nlohmann::json out;
  out["dem"] = j[0]["dem"]["metrics"];
  for (auto it = j[0]["fem"]["metrics"].begin(); it != j[0]["fem"]["metrics"].end(); ++it)
    out["fem"][it.key()] = it.value()["value"];
  if (j[0].contains("ratios")) out["ratios"] = j[0]["ratios"];
  return out;
}

}  // namespace

// Two runs of the same scene give bitwise identical metrics; an explicit run on 1 and on 2
// threads too (the slab-ordered kernel sums every particle's forces in one order).
TEST(Robust, ResultsAreDeterministic) {
  const std::string scene = BBM_SOURCE_DIR "/cases/fixed_beam.toml --set fem.refinements=3";
  EXPECT_EQ(values(run_json(scene, "a")), values(run_json(scene, "b")));
  const std::string ex = scene + " --set dem.solver=explicit --set fem.refinements=2";
  EXPECT_EQ(values(run_json(ex + " --threads 1", "c")), values(run_json(ex + " --threads 2", "d")));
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

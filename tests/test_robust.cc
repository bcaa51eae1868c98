// Robustness: determinism of results, and output that is never half written.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>

#include "cases/scene.h"
#include "dem/alloc_tuning.h"
#include "cli_util.h"

namespace fs = std::filesystem;

namespace {

using bbm::test::fresh_dir;
using bbm::test::slurp;
using bbm::test::spawn_bbm;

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

// One bbm run and its peak resident memory as the kernel counted it (wait4's ru_maxrss, KiB).
struct Peak {
  int code = -1;
  double mib = 0.0;
};
Peak peak_of(const std::vector<std::string>& args) {
  Peak p;
  const pid_t pid = spawn_bbm(args, true);
  int status = 0;
  rusage ru{};
  if (pid > 0 && ::wait4(pid, &status, 0, &ru) == pid && WIFEXITED(status)) {
    p.code = WEXITSTATUS(status);
    p.mib = static_cast<double>(ru.ru_maxrss) / 1024.0;
  }
  return p;
}

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;  // shadow memory and quarantine: the RSS is not the program's
#else
constexpr bool kAsan = false;
#endif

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
  const fs::path dir = fresh_dir("bbm_kill_");
  const pid_t pid = spawn_bbm({"run", BBM_SOURCE_DIR "/cases/fixed_beam_s025.toml", "--quiet",
                               "--set", "dem.solver=explicit", "--out", dir.string(),
                               // 9 frames of 42 MB (a 24-gon per particle): within 1 GiB
                               "--frame-every", "1000"},
                              false);
  ASSERT_GT(pid, 0);
  // Wait until the first frame is in place, then kill hard.
  for (int k = 0; k < 300; ++k) {
    bool any = false;
    // The frames are staged in a folder inside `dir` until the run ends (compare/report/output_folder.h).
    // (error codes, not exceptions: the folder may go while it is listed)
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
      any |= it->path().extension() == ".vtp";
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
    const std::string text = slurp(e.path());
    EXPECT_NE(text.rfind("</VTKFile>"), std::string::npos) << e.path();
  }
}

// The memory model (cases/scene.h) bounds the peak resident memory the kernel measures, for
// the DEM (static and explicit) and the FEM (two degrees), at sizes well above the process
// base so that the per-particle and per-DOF terms are what is tested. Upper bound: the budget
// must never let through a run that needs more; and within a factor 2, so that it does not
// refuse runs that fit easily.
TEST(Robust, MemoryModelBoundsTheMeasuredPeak) {
  if (kAsan) GTEST_SKIP() << "AddressSanitizer changes the resident set";
  const fs::path dir = fs::temp_directory_path() / ("bbm_mem_" + std::to_string(::getpid()));
  const std::string fb = BBM_SOURCE_DIR "/cases/fixed_beam.toml";
  struct Run {
    const char* what;
    std::vector<std::string> sets;
    bool fem;
  };
  const Run runs[] = {
      {"DEM static, 77k particles", {"dem.spacing=0.0125"}, false},
      {"DEM explicit, 77k particles", {"dem.spacing=0.0125", "dem.solver=explicit",
                                       "dem.max_steps=300"}, false},
      {"FEM Q2, level 6", {"fem.first_level=6", "fem.refinements=6"}, true},
      {"FEM Q3, level 5", {"fem.degree=3", "fem.first_level=5", "fem.refinements=5"}, true},
  };
  for (const Run& r : runs) {
    // The model bounds a solve: levels read from the FEM cache would not be solved.
    std::vector<std::string> args{"run", fb, "--quiet", "--only", r.fem ? "fem" : "dem",
                                  "--out", dir.string(), "--no-fem-cache"};
    for (const auto& s : r.sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    const Peak p = peak_of(args);
    // 1: a gate. The explicit run stops at its step cap short of the tolerance, which since
    // issue 11 is a failed solve (exit 3) reported in full, so results.json is still there.
    const bool capped = std::string(r.what).find("explicit") != std::string::npos;
    if (capped)
      ASSERT_EQ(p.code, 3) << r.what;
    else
      ASSERT_LE(p.code, 1) << r.what;
    std::ifstream in(dir / "results.json");
    const auto j = nlohmann::json::parse(in)[0];
    const bbm::Scene sc = bbm::load_scene(fb, [&] {
      std::vector<bbm::Override> o;
      for (const auto& s : r.sets) o.push_back(bbm::parse_override(s));
      return o;
    }());
    const bool explicit_run = sc.dem.solver == bbm::DemSolver::explicit_dynamics;
    const double model =
        r.fem ? bbm::MemoryModel::fem_mib(sc.fem, j["fem"]["dofs"].get<double>())
              : bbm::MemoryModel::dem_mib(j["dem"]["particles"].get<double>(), explicit_run);
    EXPECT_LE(p.mib, model) << r.what;
    EXPECT_GE(p.mib, 0.5 * model) << r.what;
    std::printf("  %-28s measured %7.1f MiB, model %7.1f MiB\n", r.what, p.mib, model);
  }
  fs::remove_all(dir);
}

// A scene beyond the memory budget is refused before anything is allocated: one line, exit 2,
// and the refused process never grew beyond what loading a scene takes (the model's process
// base), while the run would have needed about 3.9 GiB.
TEST(Robust, OverMemoryBudgetIsRefusedBeforeAllocating) {
  const Peak p = peak_of({"run", BBM_SOURCE_DIR "/cases/fixed_beam.toml", "--set",
                          "dem.spacing=0.004", "--set", "max_memory_mib=1000"});
  EXPECT_EQ(p.code, 2);
  if (!kAsan) {
    EXPECT_LT(p.mib, bbm::MemoryModel::base_mib);
  }
}

// With a budget that fits the DEM but not the FEM's finest level, the FEM study stops before
// the level that would not fit (and says so), and the whole run stays within the budget.
TEST(Robust, MemoryBudgetStopsTheFemStudyBeforeALevelThatWouldNotFit) {
  const fs::path dir = fs::temp_directory_path() / ("bbm_memfem_" + std::to_string(::getpid()));
  const Peak p = peak_of({"run", BBM_SOURCE_DIR "/cases/fixed_beam.toml", "--quiet", "--set",
                          "max_memory_mib=300", "--set", "fem.tolerance=1e-9", "--out",
                          dir.string()});
  ASSERT_LE(p.code, 1);
  if (!kAsan) {
    EXPECT_LE(p.mib, 300.0);
  }
  std::ifstream in(dir / "results.json");
  const auto fem = nlohmann::json::parse(in)[0]["fem"];
  EXPECT_EQ(fem["budget_reached"], true);
  EXPECT_EQ(fem["reached_tolerance"], false);
  // The level it stopped at fits, the next (4 times the DOFs) would not.
  EXPECT_LE(fem["dofs"].get<long>(), fem["memory_max_dofs"].get<long>());
  EXPECT_GT(4 * fem["dofs"].get<long>(), fem["memory_max_dofs"].get<long>());
  fs::remove_all(dir);
}

namespace {

// Start bbm with `args` and `env` (NAME=value entries), output to /dev/null. Returns the pid.
pid_t spawn_bbm_env(std::vector<std::string> args, std::vector<std::string> env) {
  return spawn_bbm(std::move(args), true, &env);
}

// The GLIBC_TUNABLES value the running process `pid` was last exec()ed with, polled until it
// contains `wanted` or the process ends; returns the last value seen and the exit code.
struct Seen {
  std::string tunables;
  int code = -1;
};
Seen watch_tunables(pid_t pid, const std::string& wanted) {
  Seen s;
  for (;;) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/environ", std::ios::binary);
    // The dynamic loader of Debian's current glibc splits GLIBC_TUNABLES in place as it parses
    // it (each ':' becomes a NUL), so /proc/PID/environ shows "GLIBC_TUNABLES=a=1", "b=2" as
    // two entries: the ones after it that name a tunable ("glibc.") are rejoined.
    std::string entry;
    bool in_tunables = false;
    while (std::getline(in, entry, '\0')) {
      if (entry.rfind("GLIBC_TUNABLES=", 0) == 0) {
        s.tunables = entry.substr(15);
        in_tunables = true;
      } else if (in_tunables && entry.rfind("glibc.", 0) == 0) {
        s.tunables += ":" + entry;
      } else {
        in_tunables = false;
      }
    }
    int status = 0;
    if (!wanted.empty() && s.tunables.find(wanted) != std::string::npos) {
      ::waitpid(pid, &status, 0);
      s.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return s;
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      s.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return s;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

}  // namespace

// The user's tunables are kept and a hugetlb value of their own is never overridden.
TEST(HugePages, TunablesAreAddedNeverOverridden) {
  EXPECT_EQ(bbm::tunables_with_huge_pages(nullptr), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(bbm::tunables_with_huge_pages(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(bbm::tunables_with_huge_pages("glibc.malloc.check=3"),
            "glibc.malloc.check=3:glibc.malloc.hugetlb=1");
  EXPECT_EQ(bbm::tunables_with_huge_pages("glibc.malloc.hugetlb=0"), "");
  EXPECT_EQ(bbm::tunables_with_huge_pages("glibc.malloc.check=3:glibc.malloc.hugetlb=2"), "");
}

// bbm runs a large model with glibc's huge-page tunable (it re-executes itself once to get it,
// before any solve starts), keeping the tunables the user set; BBM_NO_HUGE_PAGES=1, a hugetlb
// value of the user's own, and a small DEM-only run leave the process as it was started. Every
// run solves (exit 0 or 1).
TEST(HugePages, TheCliRunsWithTheTunableUnlessTold) {
  if (kAsan) GTEST_SKIP() << "AddressSanitizer's allocator is not glibc's: no re-execution";
  if (!bbm::kernel_offers_huge_pages()) GTEST_SKIP() << "this kernel offers no huge pages";
  const fs::path dir = fresh_dir("bbm_huge_");
  // About a second of work (77k particles), so the poll sees the re-executed process.
  auto args = [&](const char* out) {
    return std::vector<std::string>{"run", BBM_SOURCE_DIR "/cases/fixed_beam.toml", "--quiet",
                                    "--only", "dem", "--set", "dem.spacing=0.0125",
                                    "--out", (dir / out).string()};
  };
  const std::string path = std::string("PATH=") + (std::getenv("PATH") ? std::getenv("PATH") : "");
  {
    const Seen s = watch_tunables(
        spawn_bbm_env(args("a"), {path, "GLIBC_TUNABLES=glibc.malloc.check=0"}),
        "glibc.malloc.hugetlb=1");
    EXPECT_EQ(s.tunables, "glibc.malloc.check=0:glibc.malloc.hugetlb=1");
    EXPECT_LE(s.code, 1);
  }
  {
    const Seen s = watch_tunables(spawn_bbm_env(args("b"), {path, "BBM_NO_HUGE_PAGES=1"}), "");
    EXPECT_EQ(s.tunables, "");
    EXPECT_LE(s.code, 1);
  }
  {
    const Seen s = watch_tunables(
        spawn_bbm_env(args("c"), {path, "GLIBC_TUNABLES=glibc.malloc.hugetlb=0"}), "");
    EXPECT_EQ(s.tunables, "glibc.malloc.hugetlb=0");
    EXPECT_LE(s.code, 1);
  }
  {
    // A small DEM-only run is not worth the re-execution (compare/cli/main.cc): it runs as started.
    const Seen s = watch_tunables(
        spawn_bbm_env({"run", BBM_SOURCE_DIR "/cases/fixed_beam.toml", "--quiet", "--only",
                       "dem", "--out", (dir / "d").string()},
                      {path}),
        "glibc.malloc.hugetlb=1");
    EXPECT_EQ(s.tunables, "");
    EXPECT_LE(s.code, 1);
  }
  // The page size changes no bit of the answer.
  auto read = [&](const char* out) {
    std::ifstream in(dir / out / "results.json");
    return without_times(nlohmann::json::parse(in), (dir / out).string());
  };
  EXPECT_EQ(read("a"), read("b"));
  fs::remove_all(dir);
}

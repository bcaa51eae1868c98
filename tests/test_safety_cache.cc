// Caches that cannot lie (issue 23, item 3): every corrupt FEM level, .vtu or calibration entry
// is reported once, deleted and solved again, and the numbers are bitwise those of a run
// without the cache.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include "cases/scene.h"
#include "dem/policy.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

using bbm::test::fresh_dir;
using bbm::test::slurp;

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

struct FemRun {
  int code = -1;
  std::string err;
  nlohmann::json fem;  // results.json's fem block, without wall times and cache counts
  std::string vtu;     // the delivered .vtu's bytes
};

nlohmann::json numbers(nlohmann::json j) {
  if (j.is_object()) {
    nlohmann::json kept = nlohmann::json::object();
    for (auto& [k, v] : j.items())
      if (k.find("wall_s") == std::string::npos && k.find("cached") == std::string::npos)
        kept[k] = numbers(v);
    return kept;
  }
  if (j.is_array())
    for (auto& v : j) v = numbers(v);
  return j;
}

// The fixed beam's FEM alone, three levels: about a second.
FemRun fem_run(const fs::path& out, const std::string& cache) {
  const fs::path err = out.string() + ".err";
  const std::string cmd = std::string(BBM_CLI) + " run " BBM_SOURCE_DIR
                          "/cases/fixed_beam_s050.toml --only fem --set "
                          "fem.refinements=2 --out " + out.string() +
                          (cache.empty() ? " --no-fem-cache" : " --fem-cache " + cache) +
                          " >/dev/null 2>" + err.string();  // not --quiet: it hides warnings
  const int status = std::system(cmd.c_str());
  FemRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err);
  std::ifstream in(out / "results.json");
  if (in) r.fem = numbers(nlohmann::json::parse(in)[0]["fem"]);
  r.vtu = slurp(out / "fem_fixed_beam_s050.vtu");
  return r;
}

std::vector<fs::path> entries(const fs::path& cache, const std::string& ext) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(cache))
    if (e.path().extension() == ext) v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

uint32_t crc(const std::string& b) {
  return static_cast<uint32_t>(::crc32(0L, reinterpret_cast<const Bytef*>(b.data()),
                                       static_cast<uInt>(b.size())));
}

// A level file's payload edited and its checksum made to match again: what only the length and
// value checks can catch.
std::string forged(std::string file, const std::function<void(std::string&)>& edit) {
  std::string payload = file.substr(20);
  edit(payload);
  uint64_t n = payload.size();
  const uint32_t c = crc(payload);
  std::memcpy(file.data() + 8, &n, 8);
  std::memcpy(file.data() + 16, &c, 4);
  return file.substr(0, 20) + payload;
}

class FemCacheCorruption : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fresh_dir("bbm_cache_truth_"));
    truth_ = new FemRun(fem_run(*root_ / "nocache", ""));
    ASSERT_EQ(truth_->code, 1) << truth_->err;  // fem.refinements = 2 leaves values unconverged
  }
  // A cache filled by one run, then `damage` applied, then a second run.
  FemRun damaged(const std::string& tag, const std::function<void(const fs::path&)>& damage) {
    const fs::path cache = *root_ / ("cache_" + tag);
    fs::remove_all(cache);
    const FemRun fill = fem_run(*root_ / ("fill_" + tag), cache.string());
    EXPECT_EQ(fill.fem, truth_->fem);
    damage(cache);
    return fem_run(*root_ / ("after_" + tag), cache.string());
  }
  void expect_truth(const FemRun& r, bool warned) {
    EXPECT_EQ(r.fem, truth_->fem);
    EXPECT_EQ(r.vtu, truth_->vtu);
    EXPECT_EQ(r.err.find("corrupt") != std::string::npos, warned) << r.err;
  }
  static fs::path* root_;
  static FemRun* truth_;
};
fs::path* FemCacheCorruption::root_ = nullptr;
FemRun* FemCacheCorruption::truth_ = nullptr;

}  // namespace

TEST_F(FemCacheCorruption, AnIntactCacheGivesTheSolvedNumbers) {
  expect_truth(damaged("intact", [](const fs::path&) {}), false);
}

TEST_F(FemCacheCorruption, TruncatedLevel) {
  const FemRun r = damaged("trunc", [](const fs::path& c) {
    const fs::path f = entries(c, ".bin").back();
    fs::resize_file(f, fs::file_size(f) / 2);
  });
  expect_truth(r, true);
}

TEST_F(FemCacheCorruption, BitFlipsInHeaderAndPayload) {
  for (size_t at : {size_t(3), size_t(9), size_t(17), size_t(5000), size_t(0)}) {
    const FemRun r = damaged("flip" + std::to_string(at), [&](const fs::path& c) {
      for (const fs::path& f : entries(c, ".bin")) {
        std::string b = slurp(f);
        const size_t k = at == 0 ? b.size() - 3 : std::min(at, b.size() - 1);
        b[k] = static_cast<char>(b[k] ^ 0x10);
        write(f, b);
      }
    });
    expect_truth(r, true);
  }
}

// Another level's entry under this one's name: corrupt (its level is not the file's). Another
// problem's (its key differs, the checksum made to match): a miss, solved again, never its
// numbers.
TEST_F(FemCacheCorruption, SwappedLevelsAndKeys) {
  FemRun r = damaged("swap", [](const fs::path& c) {
    const auto bins = entries(c, ".bin");
    const std::string a = slurp(bins[0]), b = slurp(bins[1]);
    write(bins[0], b);
    write(bins[1], a);
  });
  expect_truth(r, true);
  r = damaged("key", [](const fs::path& c) {
    for (const fs::path& f : entries(c, ".bin"))
      write(f, forged(slurp(f), [](std::string& p) { p[8 + 2] ^= 0x01; }));  // "W=6;" -> "W=7;"
  });
  expect_truth(r, false);
}

TEST_F(FemCacheCorruption, ForgedLengthsAndCountsAllocateNothing) {
  // The stated payload length beyond the file: 2^40 bytes.
  FemRun r = damaged("len", [](const fs::path& c) {
    const fs::path f = entries(c, ".bin").back();
    std::string b = slurp(f);
    const uint64_t huge = 1ull << 40;
    std::memcpy(b.data() + 8, &huge, 8);
    write(f, b);
  });
  expect_truth(r, true);
  // A vector count of 2^32 inside a payload whose checksum matches: checked against the bytes
  // left before anything is allocated (the key's length is the first count).
  r = damaged("count", [](const fs::path& c) {
    const fs::path f = entries(c, ".bin").back();
    write(f, forged(slurp(f), [](std::string& p) {
      const uint64_t n = 1ull << 32;
      std::memcpy(p.data(), &n, 8);
    }));
  });
  expect_truth(r, true);
  // A forged DOF count (9 bytes into the payload after the key) with a matching checksum:
  // refused by the values' own checks (dofs > 0).
  r = damaged("dofs", [](const fs::path& c) {
    const fs::path f = entries(c, ".bin").back();
    write(f, forged(slurp(f), [](std::string& p) {
      uint64_t klen = 0;
      std::memcpy(&klen, p.data(), 8);
      const int64_t dofs = -999999999;
      std::memcpy(p.data() + 8 + klen + 4, &dofs, 8);
    }));
  });
  expect_truth(r, true);
}

TEST_F(FemCacheCorruption, TruncatedOrForeignVtuIsNeverDelivered) {
  FemRun r = damaged("vtu", [](const fs::path& c) {
    const fs::path f = entries(c, ".vtu").back();
    fs::resize_file(f, fs::file_size(f) - 100);
  });
  expect_truth(r, true);
  r = damaged("vtu2", [](const fs::path& c) {
    write(entries(c, ".vtu").back(), "<VTKFile>another problem's file</VTKFile>\n");
  });
  expect_truth(r, true);
}

// A cache folder that cannot be written (a file in its place): no cache, the same numbers.
TEST_F(FemCacheCorruption, UnwritableCacheFolderIsNoCache) {
  const fs::path notdir = *root_ / "not_a_folder";
  write(notdir, "x");
  const FemRun r = fem_run(*root_ / "ro", (notdir / "cache").string());
  EXPECT_EQ(r.fem, truth_->fem);
  EXPECT_EQ(r.vtu, truth_->vtu);
}

// Issue 25, item 5: a serial run whose every FEM level (and the finest .vtu) is in the cache
// never loads libbbm_fem.so (deal.II and ~200 libraries: 0.3-0.6 CPU-seconds of dynamic linking,
// bench/freefem/README.md "Start-up"), and says bitwise what the run that solved them said; the
// loader's own trace (LD_DEBUG=files, as tests/test_fem_stack.cc) says what was loaded.
TEST(FemCache, AWarmCacheLoadsNoFemLibrary) {
  const fs::path root = fresh_dir("bbm_cache_lazy_"), cache = root / "cache", out = root / "out";
  struct Run {
    int code = -1;
    std::string trace;
    nlohmann::json results;  // without wall times and cache counts
    std::string vtu;
  };
  const auto run = [&](const std::string& tag) {  // the DEM and the FEM, three FEM levels
    const fs::path err = root / (tag + ".err");
    const std::string cmd = "LD_DEBUG=files " + std::string(BBM_CLI) + " run " BBM_SOURCE_DIR
                            "/cases/fixed_beam_s050.toml --set fem.refinements=2 --quiet "
                            "--out " + out.string() + " --fem-cache " + cache.string() +
                            " >/dev/null 2>" + err.string();
    const int status = std::system(cmd.c_str());
    Run r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.trace = slurp(err);
    std::ifstream in(out / "results.json");
    if (in) r.results = numbers(nlohmann::json::parse(in));
    r.vtu = slurp(out / "fem_fixed_beam_s050.vtu");
    return r;
  };
  const Run cold = run("cold");  // solves, so it loads the library
  EXPECT_NE(cold.trace.find("libbbm_fem.so"), std::string::npos) << cold.trace.substr(0, 2000);
  EXPECT_NE(cold.trace.find("file=libdeal"), std::string::npos);
  ASSERT_EQ(entries(cache, ".bin").size(), 3u);  // the three levels it solved
  ASSERT_EQ(entries(cache, ".vtu").size(), 1u);
  const Run warm = run("warm");
  EXPECT_EQ(warm.trace.find("libbbm_fem"), std::string::npos) << warm.trace.substr(0, 2000);
  EXPECT_EQ(warm.trace.find("libdeal"), std::string::npos);
  EXPECT_EQ(warm.trace.find("libmpi"), std::string::npos);
  EXPECT_TRUE(warm.trace.find("libc.so") != std::string::npos) << "the trace itself works";
  EXPECT_EQ(warm.code, cold.code);  // 1: fem.refinements = 2 leaves values unconverged
  ASSERT_FALSE(cold.results.is_null());
  EXPECT_EQ(warm.results, cold.results);
  EXPECT_FALSE(cold.vtu.empty());
  EXPECT_EQ(warm.vtu, cold.vtu);
}

// The column calibration's cache: a forged lambda* (the 1.9, which once gave a
// deflection of 0.101 mm for 0.398 mm with exit 0) is never taken, whatever the file says.
TEST(CalibrationCache, ForgedOrCorruptEntriesAreRecalibrated) {
  const fs::path dir = fresh_dir("bbm_calcache_");
  bbm::Scene s = bbm::test::fixed_beam_scene(0.1);
  s.dem.calibration = bbm::CalibrationPolicy::column;
  s.dem.resolved = false;
  bbm::Scene truth = s;
  bbm::dem::resolve_calibration(truth, "");  // no cache
  bbm::Scene first = s;
  bbm::dem::resolve_calibration(first, dir.string());
  ASSERT_EQ(first.dem.lambdas, truth.dem.lambdas);
  const auto files = [&] {
    std::vector<fs::path> v;
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path());
    return v;
  }();
  ASSERT_EQ(files.size(), 1u);
  const std::string good = slurp(files[0]);
  const std::string key_and_values = good.substr(good.find('\n') + 1);
  const std::string key = key_and_values.substr(0, key_and_values.find('\n'));
  const auto with_crc = [](const std::string& rest) {
    return "BBMCAL03 " + std::to_string(crc(rest)) + "\n" + rest;
  };
  const std::vector<std::string> bad{
      "1.9 1.9 1 1 1 100\n",  // the old format
      with_crc(key + "\n1.9 1.9 0.5 -1 1 100\n"),  // checksum right, lambda* != a^(-1/b)
      good.substr(0, good.size() / 2),             // truncated
      [&] { std::string b = good; b[b.size() - 5] ^= 0x01; return b; }(),  // a flipped bit
  };
  for (const std::string& b : bad) {
    write(files[0], b);
    bbm::Scene again = s;
    bbm::dem::resolve_calibration(again, dir.string());
    EXPECT_EQ(again.dem.lambdas, truth.dem.lambdas);
    EXPECT_NE(again.dem.calibration_problem.find("corrupt"), std::string::npos);
    EXPECT_EQ(slurp(files[0]), good);  // deleted and written again whole
  }
}

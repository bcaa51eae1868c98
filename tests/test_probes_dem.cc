// The DEM on the probe scenes (issue 26): every cases/probes/*.toml (scenes a user would write:
// issue 25 owns the folder; skipped while it does not exist) with each packing under `section`
// at 10 rows across the depth (dem.spacing = H / 10).
//  - The deflection within the 2 % goal of DEM/FEM, where the calibration holds without a
//    warning and the FEM bounds its value (a gateable ratio; else printed, not judged); where it cannot (a packing that cannot reach the plane-strain nu'), the refusal
//    (exit-2 InputError on dem.calibration, naming the range) or the warning must be there
//    instead (dem/README.md, "Plane strain").
//  - Every section resultant the scene's statics fixes (cases/cut_statics.h: one side free of
//    supports, or a beam on two bearings) equals it to round-off (1e-9 of the load scale: the
//    direct solve's backward error is 1e-16), and its verdict is exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cases/cut_statics.h"
#include "cases/errors.h"
#include "cases/scene.h"
#include "compare/compare.h"
#include "compare/studies/transfer.h"
#include "dem/diagnostics.h"
#include "dem/policy.h"
#include "dem/section.h"
#include "test_util.h"

namespace bbm {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> probe_files() {
  std::vector<std::string> out;
  // BBM_PROBES_DIR: another folder of probes (a scratch set, before cases/probes/ exists).
  const char* env = std::getenv("BBM_PROBES_DIR");
  const fs::path dir = env ? fs::path(env) : fs::path(BBM_SOURCE_DIR) / "cases" / "probes";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Probes, EveryProbeOnEveryPackingUnderSection) {
  const std::vector<std::string> files = probe_files();
  if (files.empty()) GTEST_SKIP() << "no cases/probes/*.toml in this tree";
  compare::CompareOptions o;
  o.fem_cache_dir = test::fresh_dir("probes_fem").string();
  const std::string cal = test::fresh_dir("probes_cal").string();
  for (const std::string& f : files)
    for (const char* pk : {"square", "square_centered", "hexagonal"}) {
      const Scene base = load_scene(f);
      const double spacing = base.geometry.height / 10.0;
      Scene s = load_scene(f, {parse_override("dem.packing=\"" + std::string(pk) + "\""),
                               parse_override("dem.calibration=\"section\""),
                               parse_override("dem.spacing=" + std::to_string(spacing))});
      const std::string where = fs::path(f).filename().string() + " " + pk;
      try {
        dem::resolve_calibration(s, cal);
      } catch (const InputError& e) {  // the packing cannot reach the plane's nu'
        EXPECT_EQ(e.key(), "dem.calibration") << where << ": " << e.what();
        EXPECT_NE(std::string(e.what()).find("(-3/7, 1/3)"), std::string::npos) << e.what();
        continue;
      }
      const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), o);
      const std::string k = compare::deflection_metric(s);
      ASSERT_TRUE(c.ratios.count(k)) << where << ": no " << k;
      const Verdict& rv = c.ratio_verdicts.at(k);
      if (!rv.gateable())  // a FEM that cannot bound its value (a point support's log
        // singularity): no gate judges it, and neither does this test; it says so
        std::cout << "[ probes ] " << where << ": " << k << " = " << c.ratios.at(k)
                  << " not judged (" << status_name(rv.status) << ": " << rv.reason << ")\n";
      else if (dem::plane_warnings(s).empty())
        EXPECT_NEAR(c.ratios.at(k), 1.0, 0.02) << where;
      else  // said, not silent: the warning is among the case's
        EXPECT_NE(std::find(c.warnings.begin(), c.warnings.end(), dem::plane_warnings(s)[0]),
                  c.warnings.end()) << where;
      for (const char* r : {"v_quarter_kn", "m_mid_knm", "m_end_knm"}) {
        const auto v = c.dem_verdicts.find(r);
        if (v == c.dem_verdicts.end()) continue;
        // Determinate cuts say so in their reason (compare/resultants.cc); they must equal
        // statics, i.e. keep the direct solve's exact verdict.
        if (v->second.reason.find("statics") == std::string::npos ||
            v->second.reason.find("indeterminate") != std::string::npos)
          continue;
        EXPECT_EQ(v->second.status, Status::exact) << where << " " << r << ": " << v->second.reason;
        EXPECT_NE(v->second.reason.find("equals the scene's statics"), std::string::npos)
            << where << " " << r << ": " << v->second.reason;
      }
    }
}

}  // namespace
}  // namespace bbm

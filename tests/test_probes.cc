// The probes (label accuracy, issue 25): cases/probes/ holds scenes a user would write. That
// each exits 0 with its displacements and resultants certified is ctest `verify_probes`; here,
// that units do not change a verdict: the steel beam of steel_beam_mm.toml, written in mm and N,
// and the same beam in SI (every length / 1000, E and the line load in Pa and N/m) give the same
// status to every FEM and DEM value and the same DEM/FEM ratios, to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "compare/compare.h"
#include "compare/requirements.h"

using namespace bbm;

namespace {

const std::string kSteelMm = BBM_SOURCE_DIR "/cases/probes/steel_beam_mm.toml";

// The relative round-off of a case's values: the FEM's cond(K) eps at its finest level (the
// study's own floor, fem_reference/convergence.cc) plus the DEM's relative round-off of value k.
double round_off(const compare::CaseComparison& c, const std::string& k) {
  double cond = 1.0;
  for (const auto& l : c.fem.levels) cond = std::max(cond, l.condition_estimate);
  double r = cond * std::numeric_limits<double>::epsilon();
  const auto d = c.dem_verdicts.find(k);
  if (d != c.dem_verdicts.end() && std::isfinite(d->second.error_estimate) &&
      c.dem_metrics.count(k) && c.dem_metrics.at(k) != 0.0)
    r += std::abs(d->second.error_estimate / c.dem_metrics.at(k));
  return r;
}

}  // namespace

TEST(Probes, UnitsDoNotChangeAVerdict) {
  const Scene mm = load_scene(kSteelMm);
  // 1 mm = 1e-3 m, 1 N/mm^2 = 1e6 Pa, 1 N/mm = 1e3 N/m, 1 t/mm^3 = 1e12 kg/m^3.
  const Scene si = load_scene(kSteelMm, {parse_override("geometry.width=1.0"),
                                         parse_override("geometry.height=0.1"),
                                         parse_override("geometry.thickness=0.01"),
                                         parse_override("material.young=210e9"),
                                         parse_override("material.density=7850.0"),
                                         parse_override("loads.top.line_load=[0.0, -50e3]"),
                                         parse_override("dem.spacing=0.01")});
  const compare::CompareOptions o;
  const compare::CaseComparison a = compare::compare_case(mm, mm.dem.lambda(), o);
  const compare::CaseComparison b = compare::compare_case(si, si.dem.lambda(), o);
  ASSERT_EQ(a.fem.levels.size(), b.fem.levels.size());
  ASSERT_EQ(a.fem_verdicts.size(), b.fem_verdicts.size());
  for (const auto& [k, v] : a.fem_verdicts) {
    ASSERT_TRUE(b.fem_verdicts.count(k)) << k;
    EXPECT_EQ(status_name(v.status), std::string(status_name(b.fem_verdicts.at(k).status))) << k;
  }
  for (const auto& [k, v] : a.dem_verdicts)
    EXPECT_EQ(status_name(v.status), std::string(status_name(b.dem_verdicts.at(k).status))) << k;
  ASSERT_EQ(a.ratios.size(), b.ratios.size());
  ASSERT_FALSE(a.ratios.empty());
  for (const auto& [k, r] : a.ratios) {
    ASSERT_TRUE(b.ratios.count(k)) << k;
    // Both scenes' inputs differ by rounding in the last bit (0.01 m against 10 mm): the values
    // move by round-off amplified by cond(K), 10 times each side's estimate of it.
    const double tol = 10 * (round_off(a, k) + round_off(b, k));
    EXPECT_NEAR(r, b.ratios.at(k), tol * std::abs(r)) << k;
  }
  EXPECT_EQ(compare::required_failures(a).size(), compare::required_failures(b).size());
  EXPECT_TRUE(compare::required_failures(a).empty());
}

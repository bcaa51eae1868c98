// Accuracy against cost (compare/studies/study.h), the FEM level cache (fem.h, LevelCache) and
// fem.degree = "auto". No timing is asserted: only what the points are, which sizes and
// errors they carry, and invariants of the sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "compare/cli/commands.h"
#include "compare/compare.h"
#include "compare/studies/scaling.h"
#include "compare/studies/study.h"
#include "fem_reference/fem.h"
#include "test_util.h"

using namespace bbm;
namespace fs = std::filesystem;

namespace {

using test::fresh_dir;
using test::slurp;

// A small clamped-clamped beam (2 m x 0.5 m, 100 kN/m), its particle-size family of two; FEM
// levels to 3 keep every solve in milliseconds.
std::string tiny_beam(const std::string& name, double spacing, const std::string& extra = "") {
  std::ostringstream o;
  o << "name = \"" << name << "\"\nanalytic = \"fixed_beam_uniform\"\nfamily = \"tiny\"\n"
    << "[geometry]\nwidth = 2.0\nheight = 0.5\nthickness = 1.0\n"
    << "[material]\nyoung = 30e9\npoisson = 0.25\n"
    << "[supports]\nleft = \"fixed\"\nright = \"fixed\"\n"
    << "[loads.top]\nline_load = [0.0, -100e3]\n"
    << "[dem]\npacking = \"square_centered\"\nspacing = " << spacing << "\nlambda = 0.715\n"
    << "[fem]\nrefinements = 3\n" << extra;
  return o.str();
}

}  // namespace

// The study of a two-scene family, --quick: one sweep for the family (the scenes differ only in
// dem.spacing), every packing at each of the three sizes, static and explicit, FEM degrees 1 to
// 4 on levels 0 to 3; each point's errors against the converged FEM at its own places.
TEST(Study, QuickSweepOfASmallFamily) {
  const fs::path cases = fresh_dir("bbm_study_cases_"), out = fresh_dir("bbm_study_out_"),
                 cache = fresh_dir("bbm_study_cache_");
  std::ofstream(cases / "tiny_a.toml") << tiny_beam("tiny_a", 0.125);
  std::ofstream(cases / "tiny_b.toml") << tiny_beam("tiny_b", 0.0625);
  compare::StudyOptions o;
  o.target = "tiny";
  o.cases_dir = cases.string();
  o.out_dir = out.string();
  o.quick = true;
  o.fem_cache_dir = cache.string();
  std::ostringstream log;
  ASSERT_EQ(compare::cmd_study(o, log), 0) << log.str();

  const auto j = nlohmann::json::parse(slurp(out / "study.json"));
  ASSERT_EQ(j["scenes"].size(), 1u);
  const auto& sc = j["scenes"][0];
  EXPECT_EQ(sc["members"], (nlohmann::json{"tiny_a", "tiny_b"}));
  int dem_static = 0, dem_explicit = 0, fem = 0, references = 0;
  std::set<std::string> packings;
  std::set<int> degrees;
  for (const auto& p : sc["points"]) {
    if (p["status"] != "ok") continue;
    const auto& w = p["wall_s"];
    EXPECT_EQ(w["repetitions"], 3);
    EXPECT_LE(w["min"].get<double>(), w["median"].get<double>());
    EXPECT_LE(w["median"].get<double>(), w["max"].get<double>());
    EXPECT_GT(p["model_mib"].get<double>(), 0.0);
    if (p["method"] == "dem") {
      packings.insert(p["packing"].get<std::string>());
      (p["solver"] == "static" ? dem_static : dem_explicit)++;
      EXPECT_GT(p["particles"].get<long>(), 0);
      EXPECT_GT(p["bonds"].get<long>(), 0);
      for (const auto& e : p["errors"]) {
        if (e["metric"] != "v_quarter_kn" || p["solver"] != "static") continue;
        {
          // Exact statics (as the shipped fixed beam's derived gate): at a tributary boundary
          // x, the lumped loads and the symmetric reactions q L / 2 give V = q (L/2 - x)
          // whatever the bond stiffnesses; round-off only.
          EXPECT_NEAR(e["closed_form_rel_error"].get<double>(), 0.0, 1e-9) << p["label"];
        }
      }
      if (p["solver"] == "explicit") EXPECT_GT(p["steps"].get<long>(), 0);
    } else {
      ++fem;
      degrees.insert(p["degree"].get<int>());
      EXPECT_GT(p["dofs"].get<long>(), 0);
      if (p["is_reference"].get<bool>()) {
        // The reference's own level asks the same questions of the same fields: no error.
        ++references;
        for (const auto& e : p["errors"]) EXPECT_EQ(e["signed_rel_error"].get<double>(), 0.0);
      }
    }
  }
  EXPECT_EQ(packings, (std::set<std::string>{"square", "square_centered", "hexagonal"}));
  EXPECT_EQ(dem_static, 9);       // three packings x three sizes (3, 6, 12 rows)
  EXPECT_GE(dem_explicit, 3);     // at least the smallest size of each packing
  EXPECT_EQ(degrees, (std::set<int>{1, 2, 3, 4}));
  EXPECT_EQ(fem, 16);             // four degrees x levels 0..3
  EXPECT_EQ(references, 1);
  // The cheapest model of each threshold reaches it by the rule (|error| + the reference's
  // bar, there and at every finer size of its series).
  for (const auto& c : sc["cheapest"]) {
    if (c["point"].is_null()) continue;
    const auto& p = sc["points"][c["point"].get<int>()];
    for (const auto& e : p["errors"]) {
      if (e["metric"] != c["metric"]) continue;
      EXPECT_LE(std::abs(e["signed_rel_error"].get<double>()) +
                    e["reference_rel_error"].get<double>(),
                c["threshold"].get<double>());
    }
  }
  EXPECT_EQ(slurp(out / "study.csv").rfind("scene,method,status,", 0), 0u);
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("Cheapest model that reaches 10 / 5 / 2 / 1 %"), std::string::npos);

  // The chart script's data path (no matplotlib needed): every chart's series from study.json.
  const std::string script = std::string(BBM_SOURCE_DIR) + "/compare/report/study_chart.py";
  const std::string check = "/usr/bin/python3 " + script + " --check " +
                            (out / "study.json").string() + " > " + (out / "check").string() +
                            " 2>&1";
  ASSERT_EQ(WEXITSTATUS(std::system(check.c_str())), 0) << slurp(out / "check");
  EXPECT_NE(slurp(out / "check").find("tiny_a uy_max_mm: "), std::string::npos)
      << slurp(out / "check");
  // The charts themselves where matplotlib is installed (make deps installs it).
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0) {
    const std::string draw = "/usr/bin/python3 " + script + " " + (out / "study.json").string() +
                             " " + out.string() + " > /dev/null 2>&1";
    ASSERT_EQ(WEXITSTATUS(std::system(draw.c_str())), 0);
    for (const char* f : {"tiny_a_uy_max_mm.png", "tiny_a_uy_max_mm.svg", "tiny_a_cost.png"})
      EXPECT_TRUE(fs::exists(out / f)) << f;
  }
}

// The threshold rule: the reference's error bar counts against the point, and a reference
// without one (singular, undetermined) is reached by nothing.
TEST(Study, ReachingAThresholdCountsTheReferenceBar) {
  compare::PointError e;
  e.signed_rel = -0.015;
  e.reference_rel = 0.004;
  EXPECT_TRUE(compare::reaches(e, 0.02));   // 1.5 % + 0.4 % <= 2 %
  EXPECT_FALSE(compare::reaches(e, 0.01));
  e.reference_rel = 0.006;
  EXPECT_FALSE(compare::reaches(e, 0.02));  // 1.5 % + 0.6 % > 2 %
  e.reference_rel = NAN;
  EXPECT_FALSE(compare::reaches(e, 0.10));
}

// A series that crosses the reference (-3 %, then +13 %) has not converged at its crossing:
// only a point whose finer sizes stay within the threshold reaches it.
TEST(Study, ACrossingIsNotConvergence) {
  compare::SceneStudy st;
  st.metrics = {"uy_max_mm"};
  for (const auto& [rows, err] : std::vector<std::pair<int, double>>{{3, -0.15}, {4, -0.03},
                                                                     {6, 0.13}, {8, 0.04},
                                                                     {12, 0.02}}) {
    compare::StudyPoint p;
    p.method = "dem";
    p.packing = "square";
    p.solver = "static";
    p.lambda = 0.7;
    p.rows = rows;
    p.wall.median = rows * 1e-3;
    compare::PointError e;
    e.metric = "uy_max_mm";
    e.signed_rel = err;
    e.reference_rel = 0.0;
    p.errors = {e};
    st.points.push_back(p);
  }
  EXPECT_FALSE(compare::reaches_and_stays(st, 1, "uy_max_mm", 0.05));  // 6 rows: +13 %
  EXPECT_TRUE(compare::reaches_and_stays(st, 3, "uy_max_mm", 0.05));   // 8 and 12 rows
  compare::find_cheapest(st);
  for (const auto& c : st.cheapest)
    if (c.method == "DEM static" && c.threshold == 0.05) EXPECT_EQ(c.point, 3);
}

TEST(Study, UnknownTargetIsBadInput) {
  const fs::path cases = fresh_dir("bbm_study_bad_");
  std::ofstream(cases / "tiny_a.toml") << tiny_beam("tiny_a", 0.125);
  compare::StudyOptions o;
  o.target = "no_such_family";
  o.cases_dir = cases.string();
  o.out_dir = (cases / "out").string();
  std::ostringstream log;
  try {
    compare::cmd_study(o, log);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_family"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(cases / "out" / "study.json"));
}

// One FEM solve per continuum problem: a second verify solves nothing and reports the same
// numbers; a scene that differs in dem.* only reuses the levels; a changed material solves.
TEST(FemCache, SecondVerifySolvesNoFemAndAChangedSceneDoes) {
  const fs::path cases = fresh_dir("bbm_cache_cases_"), out = fresh_dir("bbm_cache_out_"),
                 cache = fresh_dir("bbm_cache_dir_");
  std::ofstream(cases / "tiny_a.toml") << tiny_beam("tiny_a", 0.125);
  compare::VerifyOptions v;
  v.cases_dir = cases.string();
  v.out_dir = out.string();
  v.quiet = true;
  v.fem_cache_dir = cache.string();
  std::ostringstream log;
  const auto fem_metrics = [&] {
    const auto j = nlohmann::json::parse(slurp(out / "results.json"));
    return j[0]["fem"]["metrics"].dump() + j[0]["ratios"].dump() + j[0]["comparison"].dump();
  };
  long n0 = fem::solves_performed();
  compare::cmd_verify(v, log);
  const long first = fem::solves_performed() - n0;
  EXPECT_GE(first, 3);  // at least three levels for a Richardson estimate
  const std::string a = fem_metrics();
  const std::string vtu = slurp(out / "fem_tiny_a.vtu");
  n0 = fem::solves_performed();
  compare::cmd_verify(v, log);
  EXPECT_EQ(fem::solves_performed() - n0, 0);
  EXPECT_EQ(fem_metrics(), a);  // the cached fields answer every question with the same bits
  EXPECT_EQ(slurp(out / "fem_tiny_a.vtu"), vtu);

  // Another particle size: the same continuum problem, no solve; its questions are its own.
  std::ofstream(cases / "tiny_a.toml", std::ios::trunc) << tiny_beam("tiny_a", 0.0625);
  n0 = fem::solves_performed();
  compare::cmd_verify(v, log);
  EXPECT_EQ(fem::solves_performed() - n0, 0);
  EXPECT_NE(fem_metrics(), a);

  // Another Young's modulus: another problem, solved.
  std::string t = tiny_beam("tiny_a", 0.125);
  t.replace(t.find("30e9"), 4, "31e9");
  std::ofstream(cases / "tiny_a.toml", std::ios::trunc) << t;
  n0 = fem::solves_performed();
  compare::cmd_verify(v, log);
  EXPECT_GE(fem::solves_performed() - n0, 3);
  (void)first;
}

// fem.degree = "auto" picks a degree whose study reaches fem.tolerance, says which and why, and
// its value is within the tolerance of an independent, much finer solve.
TEST(FemDegreeAuto, ReachesTheTolerance) {
  const fs::path dir = fresh_dir("bbm_auto_");
  std::ofstream(dir / "a.toml") << tiny_beam("tiny_a", 0.125, "degree = \"auto\"\n"
                                                              "tolerance = 1e-3\n"
                                                              "converge_on = [\"uy_max_mm\"]\n");
  const Scene s = load_scene((dir / "a.toml").string());
  EXPECT_TRUE(s.fem.degree_auto);
  compare::CompareOptions o;
  o.fem_cache_dir = (dir / "cache").string();
  const compare::CaseComparison c = compare::compare_case(s, s.dem.lambda(), o);
  EXPECT_TRUE(c.fem.reached_tolerance) << c.fem_degree_choice;
  EXPECT_GE(c.scene.fem.degree, 1);
  EXPECT_LE(c.scene.fem.degree, 4);
  EXPECT_NE(c.fem_degree_choice.find("fem.degree = auto: Q" + std::to_string(c.scene.fem.degree)),
            std::string::npos)
      << c.fem_degree_choice;
  const Verdict& vd = c.fem_verdicts.at("uy_max_mm");
  ASSERT_TRUE(vd.gateable());
  const double v = c.fem.metrics.at("uy_max_mm").value;
  EXPECT_LE(vd.error_estimate, 1e-3 * std::abs(v));
  // An independent solve: Q4 on level 4 (32 cells across the depth), asked at the same
  // particles; its own error is well below the tolerance (four orders finer in h^p), so the
  // auto value must lie within the tolerance of it (plus that error: 2x).
  const Scene q4 = load_scene((dir / "a.toml").string(),
                              {{"fem.degree", "4"}, {"fem.first_level", "4"},
                               {"fem.refinements", "4"}});
  compare::CompareOptions oq;
  oq.run_dem = false;
  const compare::CaseComparison r = compare::compare_case(q4, q4.dem.lambda(), oq);
  const double ref = r.fem.metrics.at("uy_max_mm").value;
  EXPECT_NEAR(v, ref, 2e-3 * std::abs(ref));
}

TEST(FemDegreeAuto, OnlyAutoIsAcceptedAsAString) {
  try {
    parse_scene(tiny_beam("t", 0.125, "degree = \"best\"\n"), "t.toml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fem.degree"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("auto"), std::string::npos) << e.what();
  }
}

// The study's and the growth benchmark's statistics (compare/studies/scaling.h): a power law's log-log
// slope is its exponent, whatever its constant; equal sizes or a single point give no slope;
// the median of an even count is the mean of the middle two.
TEST(Scaling, SlopeOfAPowerLawIsItsExponentAndTheMedianIsTheMiddle) {
  std::vector<std::pair<double, double>> p;
  for (double n : {19481.0, 77361.0, 308321.0, 1004276.0})
    p.emplace_back(n, 3e-6 * std::pow(n, 1.15));
  EXPECT_NEAR(compare::loglog_slope(p), 1.15, 1e-12);
  EXPECT_TRUE(std::isnan(compare::loglog_slope({{5.0, 1.0}, {5.0, 2.0}})));
  EXPECT_TRUE(std::isnan(compare::loglog_slope({{5.0, 1.0}})));
  EXPECT_EQ(compare::median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(compare::median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_TRUE(std::isnan(compare::median({})));
}

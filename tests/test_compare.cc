// The comparison module: gates parsed and applied, report structure, statics of the DEM
// sections, the ParaView bundle, the exit code of a failing gate.
#include <gtest/gtest.h>

#include <set>


#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sys/wait.h>

#include "compare/compare.h"
#include "compare/report/case_report.h"

#include "test_util.h"

using namespace bbm;
namespace fs = std::filesystem;

namespace {

using test::fresh_dir;
using test::slurp;

std::string cantilever_text() { return slurp(BBM_SOURCE_DIR "/cases/cantilever.toml"); }

}  // namespace

// Gates parse with their kind: derived ones say where their bounds come from, regression bands
// name the commit they were measured at; one-sided bounds are open on the other side.
TEST(Compare, GatesParse) {
  const Scene s = parse_scene(cantilever_text(), "c.toml");
  ASSERT_EQ(s.gates.size(), 4u);
  EXPECT_EQ(s.gates[0].metric, "m_mid_knm");
  EXPECT_EQ(s.gates[0].on, "analytic_ratio");
  EXPECT_EQ(s.gates[0].kind, GateKind::derived);
  EXPECT_FALSE(s.gates[0].why.empty());
  EXPECT_TRUE(s.gates[0].measured_at.empty());
  EXPECT_EQ(s.gates[2].metric, "uy_tip_mm");
  EXPECT_EQ(s.gates[2].kind, GateKind::regression);
  EXPECT_FALSE(s.gates[2].measured_at.empty());
  EXPECT_DOUBLE_EQ(s.gates[2].min, 0.86);
  const Scene one = parse_scene(cantilever_text() + "\n[[gates]]\nmetric = \"uy_tip_mm\"\n"
                                "kind = \"regression\"\nmeasured_at = \"abc\"\nmax = 2\n",
                                "c.toml");
  EXPECT_EQ(one.gates[4].min, -INFINITY);
  EXPECT_DOUBLE_EQ(one.gates[4].max, 2.0);
  auto bad = [&](const std::string& gate) {
    try {
      parse_scene(cantilever_text() + "\n[[gates]]\n" + gate, "c.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string ok = "kind = \"derived\"\nwhy = \"statics\"\n";
  EXPECT_NE(bad(ok + "metric = \"uy_tip_mm\"\nmin = 2\nmax = 1\n").find("gates[4].max: must not be below min"),
            std::string::npos);
  EXPECT_NE(bad(ok + "metric = \"uy_tip_mm\"\non = \"vibes\"\nmin = 0\nmax = 1\n").find("gates[4].on"),
            std::string::npos);
  EXPECT_NE(bad(ok + "min = 0\nmax = 1\n").find("gates[4].metric: missing"), std::string::npos);
  EXPECT_NE(bad(ok + "metric = \"x\"\nmin = 0\nmax = 1\nextra = 2\n").find("gates[4].extra: unknown key"),
            std::string::npos);
  EXPECT_NE(bad(ok + "metric = \"x\"\n").find("gates[4].max: missing (give min, max or both)"),
            std::string::npos);
  EXPECT_NE(bad("metric = \"x\"\nmin = 0\n").find("gates[4].kind: missing"), std::string::npos);
  EXPECT_NE(bad("metric = \"x\"\nmin = 0\nkind = \"guess\"\n").find("gates[4].kind: unknown value"),
            std::string::npos);
  EXPECT_NE(bad("metric = \"x\"\nmin = 0\nkind = \"derived\"\n").find("gates[4].why: a derived gate"),
            std::string::npos);
  EXPECT_NE(bad("metric = \"x\"\nmin = 0\nkind = \"regression\"\n").find("gates[4].measured_at: missing"),
            std::string::npos);
  EXPECT_NE(bad(ok + "metric = \"x\"\nmin = 0\nmeasured_at = \"abc\"\n").find("gates[4].measured_at: only"),
            std::string::npos);
}

// Every shipped gate is of one kind or the other, and the report keeps them apart: derived
// gates in one table, regression bands (with their commit) in another.
TEST(Compare, ShippedGatesAreDerivedOrLabelledRegressionBands) {
  int derived = 0, regression = 0;
  for (const auto& e : fs::directory_iterator(BBM_SOURCE_DIR "/cases")) {
    if (e.path().extension() != ".toml") continue;
    const Scene s = load_scene(e.path().string());
    for (const Gate& g : s.gates) {
      if (g.kind == GateKind::derived) {
        ++derived;
        EXPECT_FALSE(g.why.empty()) << e.path() << " " << g.metric;
      } else {
        ++regression;
        EXPECT_EQ(g.measured_at.size(), 7u) << e.path() << " " << g.metric << ": a short hash";
      }
    }
  }
  EXPECT_GE(derived, 5);
  EXPECT_GE(regression, 5);
  compare::CaseComparison c;
  c.scene = parse_scene(cantilever_text(), "c.toml");
  for (const Gate& g : c.scene.gates) c.gates.push_back({g, 1.0, true, false, ""});
  const std::string md = compare::gates_md({&c});
  const size_t d = md.find("### Derived gates"), r = md.find("### Regression bands");
  ASSERT_NE(d, std::string::npos);
  ASSERT_NE(r, std::string::npos);
  EXPECT_LT(d, r);
  EXPECT_LT(md.find("| cantilever | m_mid_knm | analytic_ratio"), r);
  EXPECT_GT(md.find("| cantilever | uy_tip_mm | ratio"), r);
}

// The DEM's section resultants are exact statics: at a tributary boundary b of the fixed beam,
// V = q (L/2 - b) to round-off, whatever the bond stiffnesses; the FEM agrees to its
// discretisation error.
TEST(Compare, DemSectionsAreStatics) {
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  s.fem.refinements = 3;
  s.fem.refinements_given = true;
  compare::CompareOptions o;
  const compare::CaseComparison c = compare::compare_case(s, 0.715, o);
  const double v = c.dem_metrics.at("v_quarter_kn");
  EXPECT_NEAR(v, c.analytic.at("v_quarter_kn"), 1e-9 * v);
  EXPECT_NEAR(c.ratios.at("v_quarter_kn"), 1.0, 5e-3);  // FEM stopped at level 3: ~0.3 %
  // Gates are evaluated and recorded.
  EXPECT_EQ(c.gates.size(), s.gates.size());
  EXPECT_TRUE(c.comparison.count("field_l2_rel"));
}

// verify on a folder with one scene: report, CSV, JSON and the ParaView bundle.
TEST(Compare, VerifyWritesReportCsvJsonAndVtm) {
  const fs::path cases = fresh_dir("bbm_cases_"), out = fresh_dir("bbm_verify_");
  std::ofstream(cases / "cantilever.toml") << cantilever_text();
  const std::string cmd = std::string(BBM_CLI) + " verify --quiet --cases " + cases.string() +
                          " --out " + out.string() + " > " + (out / "log").string() + " 2>&1";
  ASSERT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << slurp(out / "log");
  const std::string md = slurp(out / "report.md");
  for (const char* h : {"# Verification report", "## Table 3", "## Gates", "| quantity | unit |",
                        "| u_y,max | mm |", "| case | metric | on | value | min | max | result"})
    EXPECT_NE(md.find(h), std::string::npos) << h;
  EXPECT_EQ(slurp(out / "results.csv").rfind(compare::csv_header(), 0), 0u);
  std::ifstream in(out / "results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j.size(), 1u);
  for (const char* k : {"case", "dem", "fem", "analytic", "ratios", "gates"})
    EXPECT_TRUE(j[0].contains(k)) << k;
  EXPECT_TRUE(j[0]["fem"]["metrics"]["uy_tip_mm"]["error_estimate"].is_number());
  EXPECT_TRUE(j[0]["fem"]["metrics"]["field_sx_max_mpa"]["singular"].get<bool>());
  for (const auto& g : j[0]["gates"]) EXPECT_TRUE(g["pass"].get<bool>()) << g.dump();
  // The .vtm names both solvers' files, which exist (tests/vtk_open.py opens it with VTK).
  const std::string vtm = slurp(out / "cantilever.vtm");
  for (const char* f : {"dem_cantilever.vtp", "fem_cantilever.vtu"}) {
    EXPECT_NE(vtm.find(std::string("file=\"") + f + "\""), std::string::npos) << vtm;
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // The manifest lists every file the run wrote, and the folder holds nothing else.
  std::set<std::string> listed{"results.json", "results.csv", "report.md", "calibration.json",
                               "log"};
  for (const auto& f : j[0]["files"]) listed.insert(f.get<std::string>());
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_TRUE(listed.count(e.path().filename().string())) << e.path();
}

// A gate that cannot pass: exit code 1 and a line naming case, metric, value and bounds.
TEST(Compare, FailingGateExitsOne) {
  const fs::path dir = fresh_dir("bbm_gate_");
  std::ofstream(dir / "g.toml") << cantilever_text()
                                << "\n[[gates]]\nmetric = \"uy_tip_mm\"\nmin = 5.0\nmax = 6.0\n"
                                   "kind = \"regression\"\nmeasured_at = \"test\"\n";
  const std::string cmd = std::string(BBM_CLI) + " run " + (dir / "g.toml").string() +
                          " --quiet --set fem.refinements=2 2> " + (dir / "err").string();
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 1);
  const std::string err = slurp(dir / "err");
  EXPECT_TRUE(std::regex_search(err, std::regex("cantilever: gate uy_tip_mm \\(ratio\\) = 0\\.8\\d+ outside \\[5, 6\\]")))
      << err;
}

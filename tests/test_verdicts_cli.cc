// The cases as `bbm run` gives them (label accuracy, issue 10): each with the verdict
// its evidence allows, checked against values known without the study under test (a Q3 or Q4
// solve of the same question, closed forms, statics), and the exit code and message that go
// with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/wait.h>

#include "compare/compare.h"
#include "fem_reference/fem.h"
#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct BbmRun {
  int code = -1;
  std::string err;
  json fem;  // results.json[0]["fem"]
  json all;  // results.json[0]
};

// bbm run SCENE --quiet ARGS, with results.json read back.
BbmRun bbm_run(const std::string& scene, const std::string& args) {
  static int counter = 0;
  const fs::path dir = bbm::test::fresh_dir("bbm_verdict_" + std::to_string(counter++) + "_");
  const std::string cmd = std::string(BBM_CLI) + " run " + scene + " --quiet --out " +
                          dir.string() + " " + args + " 2> " + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  BbmRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = bbm::test::slurp(dir / "err");
  std::ifstream in(dir / "results.json");
  if (in) {
    r.all = json::parse(in)[0];
    r.fem = r.all["fem"];
  }
  fs::remove_all(dir);
  return r;
}

const std::string kFixedBeam = BBM_SOURCE_DIR "/cases/fixed_beam.toml";
const std::string kCantilever = BBM_SOURCE_DIR "/cases/cantilever.toml";

std::string status(const BbmRun& r, const std::string& k) {
  return r.fem["metrics"][k]["status"].get<std::string>();
}

// The shipped fixed beam (Q3): its converged deflections and the bounds on them, the reference
// the variants below are judged against (the honesty test checks these bounds against Q4).
const BbmRun& fixed_beam_reference() {
  static const BbmRun r = bbm_run(kFixedBeam, "");
  return r;
}

}  // namespace

// Q1 on the fixed beam (shear locking): the deflection converges at order 1.8, but its bound
// at level 5 (1.7e-3 relative) is above fem.tolerance 1e-3: not converged, never singular,
// never "tolerance reached"; the displacement gates are not gated on it, and the run exits 1
// with one line naming the case, the metric and why. The bound holds against the Q3 value.
TEST(VerdictsCli, ShearLockingIsNotConverged) {
  // Capped at level 5 (fem.refinements given): the study this scenario is about. Without the
  // cap it would go on for the required deflections up to fem.max_dofs.
  const BbmRun r = bbm_run(kFixedBeam, "--set fem.degree=1 --set fem.refinements=5");
  EXPECT_EQ(r.code, 1) << r.err;
  ASSERT_TRUE(r.fem.is_object()) << r.err;
  EXPECT_EQ(r.fem["reached_tolerance"], false);
  EXPECT_EQ(r.fem["stop_reason"], "refinements");
  for (const char* k : {"uy_max_mm", "uy_mid_mm"}) {
    EXPECT_EQ(status(r, k), "not_converged") << k;
    EXPECT_EQ(r.fem["metrics"][k]["singular"], false);
    EXPECT_TRUE(r.fem["metrics"][k]["error_estimate"].is_null());
  }
  const BbmRun& q3 = fixed_beam_reference();
  ASSERT_EQ(status(q3, "uy_max_mm"), "converged");
  const double truth = q3.fem["metrics"]["uy_max_mm"]["value"].get<double>();
  const double truth_err = q3.fem["metrics"]["uy_max_mm"]["error_estimate"].get<double>();
  const double v = r.fem["metrics"]["uy_max_mm"]["value"].get<double>();
  EXPECT_GE(r.fem["metrics"]["uy_max_mm"]["bound"].get<double>() + truth_err,
            std::abs(v - truth));
  EXPECT_NE(r.err.find("bbm: FAIL fixed_beam: uy_max_mm: FEM value not_converged, required "),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fem.refinements = 5"), std::string::npos) << r.err;
  for (const auto& g : r.all["gates"]) {
    if (g["metric"] == "uy_max_mm" || g["metric"] == "uy_mid_mm") {
      EXPECT_NE(g["note"].get<std::string>().find("not_converged"), std::string::npos) << g;
    }
  }
}

// Q1, plane strain, nu = 0.499 (volumetric locking): the deflection creeps up (0.18 mm at level
// 3, 0.32 at level 5; Q3 gives 0.369, the Q3/Q4 value), its order (0.25) is below any
// a displacement may show: undetermined, never singular, never converged; exit 1. The Q3 value
// of the same scene is 13 % away, so any estimate here would have been false.
TEST(VerdictsCli, VolumetricLockingIsUndeterminedNeverSingular) {
  const std::string strain =
      "--set fem.plane=strain --set material.poisson=0.499 --only fem --set fem.refinements=5 "
      "--set fem.degree=";
  const BbmRun r = bbm_run(kFixedBeam, strain + "1");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.fem["reached_tolerance"], false);
  for (const char* k : {"uy_max_mm", "uy_mid_mm"}) {
    const std::string st = status(r, k);
    EXPECT_TRUE(st == "undetermined" || st == "not_converged") << k << " " << st;
    EXPECT_NE(r.fem["metrics"][k]["reason"].get<std::string>().find("locking"), std::string::npos);
  }
  EXPECT_NE(r.err.find("fixed_beam: uy_mid_mm: FEM value undetermined"), std::string::npos)
      << r.err;
  // Q3 converges at order 1.18 = 2 lambda (lambda = 0.595 for nu = 0.499 in plane strain):
  // within its bound of 2e-3 relative (not quite fem.tolerance, so not_converged), that is
  // enough to show the Q1 value 13 % off.
  const BbmRun q3 = bbm_run(kFixedBeam, strain + "3");
  const json& t = q3.fem["metrics"]["uy_mid_mm"];
  ASSERT_TRUE(t["bound"].is_number()) << t;
  const double truth = t["value"].get<double>(), bound = t["bound"].get<double>();
  EXPECT_NEAR(std::abs(truth), 0.369, bound + 0.0005);  // the 3 digits
  EXPECT_GT(std::abs(r.fem["metrics"]["uy_mid_mm"]["value"].get<double>() - truth) - bound,
            0.1 * std::abs(truth));
}

// Kelly-adaptive refinement (once: "stops at 288 DOFs with u_y flagged singular"): the deflection
// converges (its bound holds against the uniform Q3 value), is never singular; the global
// sigma_x maximum is singular with its location at a clamped corner and its exponent, measured
// in the local cell size, within 0.15 of the corner's -0.219.
TEST(VerdictsCli, AdaptiveRunDeflectionConvergesCornerStressSingular) {
  const BbmRun r = bbm_run(kFixedBeam, "--set fem.adaptive=true");
  ASSERT_TRUE(r.fem.is_object()) << r.err;
  const json& u = r.fem["metrics"]["uy_mid_mm"];
  ASSERT_EQ(u["status"], "converged") << u;
  const json& t = fixed_beam_reference().fem["metrics"]["uy_mid_mm"];
  EXPECT_GE(u["error_estimate"].get<double>() + t["error_estimate"].get<double>(),
            std::abs(u["value"].get<double>() - t["value"].get<double>()));
  const json& sx = r.fem["metrics"]["field_sx_max_mpa"];
  ASSERT_EQ(sx["status"], "singular") << sx;
  EXPECT_TRUE(sx["error_estimate"].is_null());
  const double x = sx["location"]["x"].get<double>(), y = sx["location"]["y"].get<double>();
  EXPECT_TRUE((x == 0.0 || x == 6.0) && (y == 0.0 || y == 1.0)) << sx["location"];
  EXPECT_NEAR(sx["observed_exponent"].get<double>(), 0.78107 - 1, 0.15);
  for (const auto& [k, m] : r.fem["metrics"].items()) {
    if (m["kind"] == "displacement") {
      EXPECT_NE(m["status"], "singular") << k;
    }
  }
}

// Kelly-adaptive refinement on a base mesh of two cells (once: the top 30 % of two cells,
// rounded down, is no cell; the "levels" 1 and 2 were the same 56-DOF mesh solved again, and
// every value, the clamped corner's sigma_x included, read "converged to round-off"). Each level
// must have more cells and DOFs than the one before (a 2-cell mesh is refined uniformly into
// 8), and the corner stress must never be converged.
TEST(VerdictsCli, AdaptiveRefinementOfATwoCellMeshRefines) {
  const BbmRun r = bbm_run(kCantilever,
                           "--only fem --set geometry.width=2 --set geometry.height=1 "
                           "--set dem.spacing=0.1 --set fem.adaptive=true --set fem.refinements=4");
  ASSERT_TRUE(r.fem.is_object()) << r.err;
  const json& levels = r.fem["levels"];
  ASSERT_GE(levels.size(), 3u) << r.fem;
  EXPECT_EQ(levels[0]["cells"], 2);
  EXPECT_EQ(levels[1]["cells"], 8);
  for (size_t k = 1; k < levels.size(); ++k) {
    EXPECT_GT(levels[k]["cells"].get<long>(), levels[k - 1]["cells"].get<long>()) << k;
    EXPECT_GT(levels[k]["dofs"].get<long>(), levels[k - 1]["dofs"].get<long>()) << k;
  }
  const std::string st = r.fem["metrics"]["field_sx_max_mpa"]["status"];
  EXPECT_NE(st, "converged");
  EXPECT_NE(st, "exact");
}

// The cantilever with fem.tolerance = 1e-3 (once: stopped at three levels, sigma_x,max
// 19.70 -> 20.81 -> 22.40 not flagged). Shipped (Q3): the study goes to level 5 because the
// disc averages must converge too; the global sigma_x maximum is singular at the clamped edge;
// the tip deflection is converged within 1e-3 and within its bound of Timoshenko's closed form
// times the plane model's clamping (the gate's 0.99-1.0); V and M are exact statics. Exit 0:
// the one undetermined compared value is let through by name (cantilever.toml). With Q2 the
// corner evidence at level 5 does not yet agree (exponents -0.45, -0.34): undetermined, never
// "regular" or converged.
TEST(VerdictsCli, CantileverToleranceOneInAThousand) {
  const BbmRun r = bbm_run(kCantilever, "--set fem.tolerance=1e-3");
  EXPECT_EQ(r.code, 0) << r.err;
  const json& m = r.fem["metrics"];
  ASSERT_EQ(m["field_sx_max_mpa"]["status"], "singular") << m["field_sx_max_mpa"];
  EXPECT_EQ(m["field_sx_max_mpa"]["location"]["x"], 0.0);
  ASSERT_EQ(m["uy_tip_mm"]["status"], "converged");
  const double tip = m["uy_tip_mm"]["value"].get<double>();
  EXPECT_LE(m["uy_tip_mm"]["error_estimate"].get<double>(), 1e-3 * std::abs(tip));
  // P L^3 / (3 E I) + P L / (kappa G A) = 13.65333 + 0.16 mm (test_verdicts.cc).
  EXPECT_GT(std::abs(tip) / 13.81333, 0.99);
  EXPECT_LT(std::abs(tip) / 13.81333, 1.0);
  for (const char* k : {"v_quarter_kn", "m_mid_knm", "m_end_knm"}) EXPECT_EQ(m[k]["status"], "exact");
  EXPECT_NEAR(m["v_quarter_kn"]["value"].get<double>(), 100.0, 1e-6);
  // |tau_xy| is compared as a window average next to the clamped edge: the study cannot bring
  // it within fem.tolerance (once "undetermined" as a disc average, now bounded above the
  // tolerance: not_converged); either way never converged, never gated.
  const std::string txy = m["txy_abs_mpa"]["status"];
  EXPECT_TRUE(txy == "undetermined" || txy == "not_converged") << txy;

  const BbmRun q2 = bbm_run(kCantilever, "--set fem.tolerance=1e-3 --set fem.degree=2");
  const std::string st = q2.fem["metrics"]["field_sx_max_mpa"]["status"];
  EXPECT_EQ(st, "undetermined");
  EXPECT_TRUE(q2.fem["metrics"]["field_sx_max_mpa"]["error_estimate"].is_null());
  // sx_max_mpa (the window at the clamped corner) cannot be bounded: reported so, and let
  // through by name in cantilever.toml, so the run exits 0 with it marked.
  const std::string sx = q2.fem["metrics"]["sx_max_mpa"]["status"];
  EXPECT_TRUE(sx != "converged" && sx != "exact") << sx;
  EXPECT_EQ(q2.code, 0) << q2.err;
}

namespace {

// A cantilever L/h = 100 or 200, 0.1 m deep, 100 N at the tip, three particle rows (square).
std::string slender(double length) {
  std::ostringstream o;
  o << "name = \"slender\"\nanalytic = \"cantilever_end_load\"\n[geometry]\nwidth = " << length
    << "\nheight = 0.1\nthickness = 0.1\n[material]\nyoung = 30e9\npoisson = 0.25\n"
       "[supports]\nleft = \"fixed\"\n[loads.right]\ntotal_force = [0.0, -100.0]\n"
       "[dem]\npacking = \"square\"\nspacing = 0.05\nlambda = 1.0\n"
       "[fem]\ndegree = 2\nrefinements = 2\ntolerance = 1e-3\n"
       "[compare]\nmetrics = [\"uy_tip_mm\", \"v_quarter_kn\", \"m_mid_knm\"]\n";
  return o.str();
}

}  // namespace

// Slender beams solve with CHOLMOD and UMFPACK (once refused from L/h = 80 on a relative
// residual of 1e-8) and the DEM (once refused from L/h = 60). Each level's backward error is
// a few round-offs (below 1e-14, the refusal is 1e-10) and the solver that ran is named. The
// tip deflection is exact or converged within 1e-3 and agrees with Euler-Bernoulli + Timoshenko
// P L^3 / (3 E I) + P L / (kappa G A) to 1e-3 (the clamped face's model error is of order
// (h / L)^2 here); both solvers agree to 1e-6; V is the end load exactly (statics) in both
// methods.
TEST(VerdictsCli, SlenderBeamsSolveWithBothSolvers) {
  const fs::path dir = bbm::test::fresh_dir("bbm_slender_");
  for (double L : {10.0, 20.0}) {
    const fs::path scene = dir / ("slender" + std::to_string(static_cast<int>(L)) + ".toml");
    std::ofstream(scene) << slender(L);
    double tips[2];
    int k = 0;
    for (const char* solver : {"cholmod", "umfpack"}) {
      const BbmRun r = bbm_run(scene.string(), std::string("--set fem.solver=") + solver);
      ASSERT_EQ(r.code, 0) << L << " " << solver << ": " << r.err;
      for (const auto& l : r.fem["levels"]) {
        EXPECT_EQ(l["solver"], solver);
        EXPECT_LT(l["backward_error"].get<double>(), 1e-14) << l;
      }
      const json& m = r.fem["metrics"];
      const std::string st = m["uy_tip_mm"]["status"];
      EXPECT_TRUE(st == "exact" || st == "converged") << m["uy_tip_mm"];
      const double tip = std::abs(m["uy_tip_mm"]["value"].get<double>());
      const double E = 30e9, I = 0.1 * 1e-3 / 12, G = E / 2.5, A = 0.01, P = 100.0;
      const double timo = (P * L * L * L / (3 * E * I) + P * L / (5.0 / 6.0 * G * A)) * 1e3;
      EXPECT_NEAR(tip / timo, 1.0, 1e-3) << L << " " << solver;
      EXPECT_LE(m["uy_tip_mm"]["error_estimate"].get<double>(), 1e-3 * tip);
      EXPECT_NEAR(m["v_quarter_kn"]["value"].get<double>(), 0.1, 1e-6);
      // The DEM's cut is exact statics up to its solve's round-off: cond(K) of a 200-bond
      // cantilever chain is 6e9 (test_beam.cc), 10 cond eps = 1.3e-5 relative.
      EXPECT_NEAR(r.all["dem"]["metrics"]["v_quarter_kn"].get<double>(), 0.1, 1.3e-6);
      tips[k++] = tip;
    }
    EXPECT_NEAR(tips[0], tips[1], 1e-6 * tips[0]) << L;
  }
  fs::remove_all(dir);
}

// Exit codes (issue 25). The Q2 cantilever, FEM only: its compared displacements and
// resultants are certified (the cantilever is statically determinate: V and M are statics), so
// the run exits 0, and whatever the study cannot certify is a stress value, listed in
// results.json's `uncertified` as not required, never failing. Requiring one of them by name
// (compare.require) in the same study (capped at its last level) makes the run exit 1 with one
// line naming it. compare.allow_unconverged
// is deprecated: it changes nothing (same exit code, same statuses) and says so in a warning;
// its malformed forms and a bad compare.require name stay bad input (exit 2, one line).
TEST(VerdictsCli, RequiredValuesDecideTheExitCode) {
  const std::string q2 = "--set fem.degree=2 --only fem ";
  const BbmRun base = bbm_run(kCantilever, q2);
  EXPECT_EQ(base.code, 0) << base.err;
  for (const char* k : {"uy_max_mm", "uy_tip_mm", "uy_mid_mm", "v_quarter_kn", "m_mid_knm",
                        "m_end_knm"}) {
    const std::string st = base.fem["metrics"][k]["status"];
    EXPECT_TRUE(st == "converged" || st == "exact") << k << " " << st;
  }
  ASSERT_TRUE(base.all["uncertified"].is_array());
  ASSERT_FALSE(base.all["uncertified"].empty()) << "the clamped corners' stress extremes";
  std::string stress;
  for (const json& u : base.all["uncertified"]) {
    const std::string k = u["metric"];
    EXPECT_NE(k.find("_mpa"), std::string::npos) << k;
    EXPECT_EQ(u["required"], false) << k;
    EXPECT_FALSE(u["reason"].get<std::string>().empty()) << k;
    EXPECT_NE(base.fem["metrics"][k]["status"], "converged") << k;
    if (stress.empty() && k.find("_eq10_") == std::string::npos) stress = k;
  }
  ASSERT_FALSE(stress.empty());
  // A required value is refined for past level 5; capped at the base run's last level
  // (fem.refinements given), the study has no more evidence for it than the base run had.
  const std::string cap = std::to_string(base.fem["levels"].back()["level"].get<int>());
  const BbmRun req = bbm_run(kCantilever, q2 + "--set fem.refinements=" + cap +
                                              " --set 'compare.require=[\"" + stress + "\"]'");
  EXPECT_EQ(req.code, 1) << req.err;
  EXPECT_NE(req.err.find("cantilever: " + stress + ": FEM value "), std::string::npos) << req.err;
  EXPECT_NE(req.err.find("required (compare.require)"), std::string::npos) << req.err;

  const BbmRun dep = bbm_run(kCantilever, q2 + "--set compare.allow_unconverged=true");
  EXPECT_EQ(dep.code, base.code) << dep.err;
  EXPECT_EQ(dep.fem["metrics"][stress]["status"], base.fem["metrics"][stress]["status"]);
  EXPECT_NE(dep.err.find("compare.allow_unconverged: deprecated, and it does nothing"),
            std::string::npos) << dep.err;
  const BbmRun bad = bbm_run(kCantilever, "--set compare.allow_unconverged=yes");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("compare.allow_unconverged: expected true, false or an array of metric "
                         "names, got a string"),
            std::string::npos) << bad.err;
  const BbmRun unknown = bbm_run(kCantilever, "--set 'compare.allow_unconverged=[\"sy_min_mpa\"]'");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("compare.allow_unconverged: \"sy_min_mpa\" is not a compared metric"),
            std::string::npos) << unknown.err;
  EXPECT_EQ(std::count(unknown.err.begin(), unknown.err.end(), '\n'), 1) << unknown.err;
  const BbmRun no_name = bbm_run(kCantilever, "--set 'compare.require=[\"uy_foo_mm\"]'");
  EXPECT_EQ(no_name.code, 2);
  EXPECT_NE(no_name.err.find("compare.require: unknown metric \"uy_foo_mm\""), std::string::npos)
      << no_name.err;
  const BbmRun not_compared = bbm_run(kCantilever, "--set 'compare.require=[\"sy_min_mpa\"]'");
  EXPECT_EQ(not_compared.code, 2);
  EXPECT_NE(not_compared.err.find("compare.require: \"sy_min_mpa\" is not a compared metric"),
            std::string::npos) << not_compared.err;
  EXPECT_EQ(std::count(not_compared.err.begin(), not_compared.err.end(), '\n'), 1)
      << not_compared.err;
}

// A level whose solve fails ends the study at the level before it: the levels already solved
// are kept, every value not settled says why, and the failure is named. A failure of the first
// level leaves nothing to fall back on: SolverError (exit 3 in the CLI).
TEST(VerdictsCli, AFailedLevelKeepsTheLevelsBefore) {
  using namespace bbm;
  const Scene s = load_scene(kFixedBeam);
  fem::SolveOptions o;
  o.degree = 2;
  o.fail_at_level = 3;
  const fem::Study st = fem::converge(
      s, o, [&](const fem::Sampler& smp) { return fem::standard_answers(s, smp); },
      {"uy_mid_mm"}, 0);
  ASSERT_EQ(st.levels.size(), 3u);
  EXPECT_EQ(st.stop_reason, "solver");
  EXPECT_NE(st.failure.find("level 3 failed"), std::string::npos) << st.failure;
  EXPECT_NE(st.failure.find("those of level 2"), std::string::npos) << st.failure;
  EXPECT_EQ(st.finest.level, 2);
  EXPECT_FALSE(st.reached_tolerance);
  const Verdict& v = st.metrics.at("uy_mid_mm").verdict;
  EXPECT_FALSE(v.gateable());
  EXPECT_NE(v.reason.find("level 3 failed"), std::string::npos) << v.reason;
  o.fail_at_level = 0;
  EXPECT_THROW(fem::converge(s, o, [&](const fem::Sampler& smp) { return fem::standard_answers(s, smp); },
                             {"uy_mid_mm"}, 0),
               SolverError);
}

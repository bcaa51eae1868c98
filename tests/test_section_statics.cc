// Section resultants are statics on every packing and calibration policy (issue 26; the cut's
// rule is dem/section.h's, dem/README.md "Section resultants").
//
// On a statically determinate cut the free body on the side without supports is loaded by the
// scene's loads alone, so V and M there follow from the loads by hand, whatever the DEM's
// stiffness: this holds exactly for the discrete model once (i) every bond and wall anchor
// that joins the two sides is counted, (ii) no particle centre is left on the cut, and (iii) the
// model's load is the scene's force system (each share at its point on the edge). The expected
// values below are those closed forms; the tolerance is round-off of the sums (1e-9 relative:
// the direct solve's backward error is 1e-16 and the bonds' forces cancel down to the resultant
// over at most a few hundred terms).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cases/cut_statics.h"
#include "cases/scene.h"
#include "compare/bars.h"
#include "compare/compare.h"
#include "compare/resultants.h"
#include "dem/model.h"
#include "dem/policy.h"
#include "dem/section.h"
#include "test_util.h"

namespace bbm {
namespace {

const char* kPackings[] = {"square", "square_centered", "hexagonal"};
const char* kPolicies[] = {"paper", "column", "lattice", "section"};

// A scene from inline TOML with the packing and policy set, calibrated (the column policy's
// calibration is cached in a folder of this process).
Scene calibrated(const std::string& toml, const std::string& packing, const std::string& policy) {
  std::string t = toml + "packing = \"" + packing + "\"\n";
  if (policy == "paper")
    t += "lambda = 0.715\n";
  else if (policy == "column")
    t += "lambda = \"calibrate\"\n";
  else
    t += "calibration = \"" + policy + "\"\n";
  Scene s = parse_scene(t, "inline");
  static const std::string cache = test::fresh_dir("section_statics_cal").string();
  dem::resolve_calibration(s, cache);
  return s;
}

// The top edge's tributary boundaries of the DEM packing: where the lumped top load and the
// continuous one give the same V and M.
std::vector<double> top_boundaries(const dem::Model& m) {
  const auto& top = m.particles.on(Edge::top);
  std::vector<double> b;
  for (size_t k = 0; k + 1 < top.size(); ++k)
    b.push_back(0.5 * (m.particles.x[top[k]] + m.particles.x[top[k + 1]]));
  return b;
}

double nearest(const std::vector<double>& v, double x) {
  return *std::min_element(v.begin(), v.end(), [x](double a, double b) {
    return std::abs(a - x) < std::abs(b - x);
  });
}

// Cantilever 2 m x 0.5 m x 0.5 m, clamped on the left, P = 100 kN down on the right edge;
// 10 spacings across the depth.
const std::string kCantilever = R"(
name = "cantilever_statics"
[geometry]
width = 2.0
height = 0.5
thickness = 0.5
[material]
young = 30e9
poisson = 0.25
[supports]
left = "fixed"
[loads.right]
total_force = [0.0, -100e3]
[dem]
spacing = 0.05
)";

// The right part is free: it exerts on the left part the load itself, V = -P (down), and about
// (x, H/2) M = (L - x)(-P) = -P (L - x) (hogging), N = 0, at every cut x.
TEST(SectionStatics, CantileverEveryPackingEveryPolicyEveryCut) {
  const double P = 100e3, L = 2.0, yc = 0.25, s = 0.05;
  for (const char* pk : kPackings)
    for (const char* po : kPolicies) {
      const Scene sc = calibrated(kCantilever, pk, po);
      const dem::Model m = dem::build_model(sc, sc.dem.lambda());
      const dem::Result r = dem::post_process(m, dem::solve_static(m));
      // Next to the clamp (x = r: through the hexagonal odd rows' end discs and their anchors;
      // x = s: through a column of square centres), inside, midspan, next to the loaded end
      // (x = L - r: through the odd rows' loaded end discs). Not x in (0, r) under `paper` with
      // the hexagonal packing: its clamp holds the odd rows' discs at x = r, so such a cut has
      // supports on both sides; nor x in (L - r, L): it would part those discs from their
      // loads' points on the edge (dem/README.md, "Section resultants").
      std::vector<double> cuts{0.5 * s, s, 0.37, 0.5 * L, L - s, L - 0.5 * s};
      if (std::string(pk) != "hexagonal" || std::string(po) != "paper") cuts.push_back(0.013);
      for (double x : cuts) {
        const auto f = compare::dem_section(m, r, x, yc);
        const std::string where = std::string(pk) + " " + po + " x = " + std::to_string(x);
        EXPECT_NEAR(f.V, -P, 1e-9 * P) << where;
        EXPECT_NEAR(f.M, -P * (L - x), 1e-9 * P * L) << where;
        EXPECT_NEAR(f.N, 0.0, 1e-9 * P) << where;
      }
    }
}

// Beam 3 m x 0.3 m x 0.3 m on two bearing plates 0.06 m wide centred 0.06 m from its ends
// (pinned, roller), q = 20 kN/m down on the top; 10 spacings across the depth.
const std::string kSimple = R"(
name = "simple_statics"
[geometry]
width = 3.0
height = 0.3
thickness = 0.3
[material]
young = 30e9
poisson = 0.25
[supports]
[[supports.bearing]]
edge = "bottom"
at = 0.06
width = 0.06
holds = "pinned"
[[supports.bearing]]
edge = "bottom"
at = 2.94
width = 0.06
holds = "roller_x"
[loads.top]
line_load = [0.0, -20e3]
[dem]
spacing = 0.03
)";

// Symmetric: each plate's reaction R = q W / 2 passes through its centre (a rotating plate,
// cases/scene.h), x_a = 0.06. The left part's forces: R at x_a (when x > x_a) and the load
// -q x at x/2. The right part exerts minus them: V = -(R - q x), about (x, H/2)
// M = -(R (x_a - x) - q x (x/2 - x)) = R (x - x_a) - q x^2 / 2 (sagging positive); on the
// overhang left of the plate (no R): V = q x, M = -q x^2 / 2. Cuts at the top's tributary
// boundaries (the lumped load is the continuous one only there): on the overhang, next to
// the plate's outer and inner ends, at a quarter, at midspan, next to the right plate.
TEST(SectionStatics, SimplySupportedEveryPackingEveryPolicy) {
  const double q = 20e3, W = 3.0, xa = 0.06, plate_hi = 0.09, R = q * W / 2, yc = 0.15;
  for (const char* pk : kPackings)
    for (const char* po : kPolicies) {
      const Scene sc = calibrated(kSimple, pk, po);
      const dem::Model m = dem::build_model(sc, sc.dem.lambda());
      const dem::Result r = dem::post_process(m, dem::solve_static(m));
      const std::vector<double> b = top_boundaries(m);
      std::vector<double> cuts{b.front()};  // the overhang: the first boundary, left of the plate
      for (double x : b)  // next to the plate: the first boundary at or past its inner end
        if (x >= plate_hi - 1e-12) {
          cuts.push_back(x);
          break;
        }
      for (double x : {0.25 * W, 0.5 * W, W - 0.12}) cuts.push_back(nearest(b, x));
      for (double x : cuts) {
        const bool span = x > xa;
        const double V = span ? -(R - q * x) : q * x;
        const double M = (span ? R * (x - xa) : 0.0) - 0.5 * q * x * x;
        const auto f = compare::dem_section(m, r, x, yc);
        const std::string where = std::string(pk) + " " + po + " x = " + std::to_string(x);
        EXPECT_NEAR(f.V, V, 1e-9 * q * W) << where;
        EXPECT_NEAR(f.M, M, 1e-9 * q * W * W) << where;
      }
    }
}

// The cut's rule: a particle centre on the cut goes with the nearer end, and the split passes
// through no centre (halfway to the next column). Hexagonal, 10 rows: the odd rows' end discs
// at x = r lie on the cut x = r (left half: they go left); at midspan mirrored.
TEST(SectionStatics, CutNeverPassesThroughAParticleCentre) {
  const Scene sc = calibrated(kCantilever, "hexagonal", "section");
  const dem::Model m = dem::build_model(sc, sc.dem.lambda());
  const double r = 0.025;
  for (double x : {r, 3 * r, 1.0 - r, 1.0 + r, 2.0 - r}) {
    const dem::SectionCut c = dem::section_cut(m, x, 0.25);
    EXPECT_TRUE(c.through_centres()) << x;
    EXPECT_NEAR(c.split, x < 1.0 ? x + 0.5 * r : x - 0.5 * r, 1e-12) << x;
    for (int k = 0; k < m.particles.size(); ++k)
      EXPECT_GT(std::abs(m.particles.x[k] - c.split), 0.4 * r) << x;
  }
  EXPECT_FALSE(dem::section_cut(m, 0.013, 0.25).through_centres());
}

// The model's load is the scene's force system: for each load share, the force at the
// particle's centre plus the couple added on its rotation equal the share at its point on the
// edge. So over the whole body Sum (x_p F_y - y_p F_x + C_p) = the continuum's moment about the
// origin: for the right edge's P down at x = W, -P W; for the top's q down over [0, W],
// -q W^2 / 2; for a horizontal top load t along x, -t W H.
TEST(SectionStatics, ModelLoadIsTheScenesForceSystem) {
  const std::string toml = R"(
name = "loads"
[geometry]
width = 2.0
height = 0.5
thickness = 0.5
[material]
young = 30e9
poisson = 0.25
[supports]
left = "fixed"
[loads.right]
total_force = [0.0, -100e3]
[loads.top]
line_load = [5e3, -20e3]
[dem]
spacing = 0.05
)";
  const double P = 100e3, q = 20e3, t = 5e3, W = 2.0, H = 0.5;
  for (const char* pk : kPackings) {
    const Scene sc = calibrated(toml, pk, "paper");
    const dem::Model m = dem::build_model(sc, sc.dem.lambda());
    double M = 0;
    for (int k = 0; k < m.particles.size(); ++k)
      M += m.particles.x[k] * m.f_ext[3 * k + 1] - m.particles.y[k] * m.f_ext[3 * k] +
           m.f_ext[3 * k + 2];
    EXPECT_NEAR(M, -P * W - q * W * W / 2 - t * W * H, 1e-9 * P * W) << pk;
  }
}

}  // namespace
}  // namespace bbm

namespace bbm {
namespace {

// The verdicts (compare/resultants.h). On the cantilever every cut is determinate: each
// resultant of the direct solve is `exact` and its reason says it equals statics. On the fixed
// beam (clamped both ends) the moments are not fixed by statics: `converged`, the reason says
// the bar covers the solve and the definition. Under `paper` the hexagonal fixed beam's end cut
// x = s/2 = r runs through the odd rows' clamped end discs: its bar holds their reactions'
// moment, so it is far above round-off (at least 1e-6 of the value; the clamp's reactions are
// of the order of the shear q L / 2 times r).
TEST(SectionStatics, VerdictIsExactOnlyWhereStaticsChecksTheDefinition) {
  compare::CompareOptions o;
  o.run_fem = false;
  for (const char* po : {"paper", "section"}) {
    const Scene cant = calibrated(kCantilever, "hexagonal", po);
    const compare::CaseComparison c = compare::compare_case(cant, cant.dem.lambda(), o);
    for (const char* k : {"v_quarter_kn", "m_mid_knm", "m_end_knm"}) {
      const Verdict& v = c.dem_verdicts.at(k);
      EXPECT_EQ(v.status, Status::exact) << po << " " << k << ": " << v.reason;
      EXPECT_NE(v.reason.find("equals the scene's statics"), std::string::npos) << v.reason;
    }
    // V = P = 100 kN at every cut of the cantilever.
    EXPECT_NEAR(c.dem_metrics.at("v_quarter_kn"), 100.0, 1e-9);
  }
  Scene fixed = test::fixed_beam_scene(0.1);
  fixed.dem.packing = Packing::hexagonal;
  dem::resolve_calibration(fixed, "");
  const compare::CaseComparison c = compare::compare_case(fixed, fixed.dem.lambda(), o);
  for (const char* k : {"m_mid_knm", "m_end_knm", "v_quarter_kn"}) {
    const Verdict& v = c.dem_verdicts.at(k);
    EXPECT_EQ(v.status, Status::converged) << k;
    EXPECT_NE(v.reason.find("indeterminate"), std::string::npos) << v.reason;
    EXPECT_NE(v.reason.find("definition"), std::string::npos) << v.reason;
  }
  const Verdict& end = c.dem_verdicts.at("m_end_knm");
  EXPECT_GT(end.error_estimate, 1e-6 * c.dem_metrics.at("m_end_knm")) << end.reason;
  EXPECT_NE(end.reason.find("other side"), std::string::npos) << end.reason;
}

}  // namespace
}  // namespace bbm

namespace bbm {
namespace {

// The statics oracle itself (cases/cut_statics.h), against hand values. A cantilever clamped on
// the right with P down on the left edge: the left part is free, the right exerts minus its
// load, V = +P, and about (x, yc) M = -(0 - x)(-P) = -P x. The beam on two plates of
// kSimple: V = -(R - q x), M = R (x - x_a) - q x^2 / 2. No answer for a cut through a plate,
// nor for a beam clamped at both ends.
TEST(SectionStatics, CutStaticsByHand) {
  Scene c = parse_scene(R"(
name = "right_clamped"
[geometry]
width = 2.0
height = 0.5
thickness = 0.5
[material]
young = 30e9
poisson = 0.25
[supports]
right = "fixed"
[loads.left]
total_force = [0.0, -100e3]
[dem]
packing = "square"
spacing = 0.05
lambda = 0.7
)", "inline");
  const auto a = cut_statics(c, 0.7, 0.25);
  ASSERT_TRUE(a);
  EXPECT_NEAR(a->V, 100e3, 1e-6);
  EXPECT_NEAR(a->M, -100e3 * 0.7, 1e-6);
  Scene s = parse_scene(kSimple + "packing = \"square\"\nlambda = 0.7\n", "inline");
  const double q = 20e3, R = q * 3.0 / 2, x = 1.1;
  const auto b = cut_statics(s, x, 0.15);
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->V, -(R - q * x), 1e-6);
  EXPECT_NEAR(b->M, R * (x - 0.06) - 0.5 * q * x * x, 1e-6);
  EXPECT_FALSE(cut_statics(s, 0.07, 0.15));  // inside the left plate [0.03, 0.09]
  EXPECT_FALSE(cut_statics(test::fixed_beam_scene(0.1), 1.5, 0.5));
  EXPECT_NEAR(load_scale(s), q * 3.0, 1e-6);
}

}  // namespace
}  // namespace bbm

namespace bbm {
namespace {

// A cut the scene's statics fixes but the DEM's free body does not match is not exact: under
// `paper` the hexagonal clamp holds the odd rows' end discs at x = r, so a cut at x = 0.013 < r
// has clamp reactions on its right part. The verdict says it differs from statics and its bar
// covers the difference (|value - P (L - x)| <= bar).
TEST(SectionStatics, ACutThatMissesStaticsIsNotExact) {
  const Scene sc = calibrated(kCantilever, "hexagonal", "paper");
  const dem::Model m = dem::build_model(sc, sc.dem.lambda());
  const dem::Result r = dem::post_process(m, dem::solve_static(m));
  const compare::ResultantQuestion q{"m_end_knm", 0.013, 0.25, true};
  const double v = compare::dem_resultant(m, r, q);
  const Verdict vd = compare::resultant_verdict(sc, m, r, q, v, Verdict::exact_value(1e-12));
  EXPECT_EQ(vd.status, Status::converged) << vd.reason;
  EXPECT_NE(vd.reason.find("differs from the scene's statics"), std::string::npos) << vd.reason;
  const double statics = 100.0 * (2.0 - 0.013);  // P (L - x) [kN m]
  EXPECT_GT(std::abs(v - statics), 1e-3 * statics);  // the clamp's reactions, not round-off
  EXPECT_LE(std::abs(v - statics), vd.error_estimate * (1 + 1e-12));
}

}  // namespace
}  // namespace bbm

// Bearings (points and plates) and patch loads: the beam-theory closed forms against hand
// formulas, the statics of a rotating plate in both solvers, the mechanism check, the FEM mesh
// lines, and the bad-input catalogue of [[supports.bearing]] and [[loads.patch]].
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "cases/analytic.h"
#include "cases/beam_statics.h"
#include "cases/supports.h"
#include "dem/model.h"
#include "dem/supports.h"
#include "fem_reference/fem.h"

using namespace bbm;

namespace {

// A beam W x H x b on two bottom bearings (points when width = 0) under q on the top edge.
std::string beam_toml(double W, double H, double b, double xa, double xb, double width,
                      const std::string& load, const std::string& extra = "") {
  auto f = [](double v) { return std::to_string(v); };
  return "analytic = \"simply_supported\"\n[geometry]\nwidth = " + f(W) + "\nheight = " + f(H) +
         "\nthickness = " + f(b) + "\n[material]\nyoung = 30e9\npoisson = 0.25\n[supports]\n"
         "[[supports.bearing]]\nedge = \"bottom\"\nat = " + f(xa) + "\nwidth = " + f(width) +
         "\nholds = \"pinned\"\n[[supports.bearing]]\nedge = \"bottom\"\nat = " + f(xb) +
         "\nwidth = " + f(width) + "\nholds = \"roller_x\"\n" + load +
         "[dem]\npacking = \"square_centered\"\nspacing = 0.06\nlambda = 0.715\n" + extra;
}

const std::string kUniform = "[loads.top]\nline_load = [0.0, -20e3]\n";

constexpr double kKappa = 5.0 / 6.0;

}  // namespace

// Supports at the very ends (no overhang), uniform q: the textbook 5 q L^4 / (384 E I) and the
// Timoshenko shear term q L^2 / (8 kappa G A) (unit-load method: int V vbar = 2 int_0^{L/2}
// q (L/2 - x) / 2 dx = q L^2 / 8), reactions q L / 2, M_mid = q L^2 / 8. Exact in exact
// arithmetic (Gauss is exact on these polynomials): 1e-12.
TEST(SimpleBeam, UniformLoadMatchesTheTextbook) {
  const Scene s = parse_scene(beam_toml(6.0, 0.6, 0.3, 0.0, 6.0, 0.0, kUniform), "ss");
  const double L = 6.0, q = 20e3, E = 30e9, G = E / 2.5, I = 0.3 * 0.216 / 12, A = 0.18;
  double bend, shear;
  simple_beam_deflection(s, 3.0, bend, shear);
  EXPECT_NEAR(bend, 5 * q * std::pow(L, 4) / (384 * E * I), 1e-12 * bend);
  EXPECT_NEAR(shear, q * L * L / (8 * kKappa * G * A), 1e-12 * shear);
  const auto m = analytic_metrics(s);
  EXPECT_NEAR(m.at("m_mid_knm"), q * L * L / 8 * 1e-3, 1e-9);
  EXPECT_NEAR(m.at("r_left_kn"), q * L / 2 * 1e-3, 1e-9);
  EXPECT_NEAR(m.at("sx_mid_bottom_mpa"), q * L * L / 8 * 0.3 / I * 1e-6, 1e-9);
  double v, mm;
  ASSERT_TRUE(analytic_section(s, 1.5, v, mm));
  EXPECT_NEAR(v, q * (L / 2 - 1.5) * 1e-3, 1e-9);            // V = q (L/2 - x)
  EXPECT_NEAR(mm, q * 1.5 * (L - 1.5) / 2 * 1e-3, 1e-9);     // M = q x (L - x) / 2
}

// A central patch p over [L/2 - c, L/2 + c] (F = 2 p c): integrating the point-load deflection
// P a (3 L^2 - 4 a^2) / (48 E I) over the patch gives (2 p / (48 E I)) [5 L^4/16 - (3 L^2/2) u^2
// + u^4] with u = L/2 - c; shear M_mid / (kappa G A) with M_mid = F (L - c) / 4. As c -> 0 this
// is F L^3 / (48 E I) + F L / (4 kappa G A).
TEST(SimpleBeam, CentralPatchMatchesTheIntegratedPointLoad) {
  const double L = 0.6, c = 0.0225, F = 20e3, p = F / (2 * c), E = 30e9, G = E / 2.5;
  const double I = 0.15 * std::pow(0.15, 3) / 12, A = 0.15 * 0.15, u = L / 2 - c;
  const std::string patch = "[[loads.patch]]\nedge = \"top\"\nat = 0.3\nwidth = 0.045\n"
                            "total_force = [0.0, -20e3]\n";
  const Scene s = parse_scene(beam_toml(0.6, 0.15, 0.15, 0.0, 0.6, 0.0, patch), "tpb");
  double bend, shear;
  simple_beam_deflection(s, 0.3, bend, shear);
  const double eb = 2 * p / (48 * E * I) * (5 * std::pow(L, 4) / 16 - 1.5 * L * L * u * u +
                                            std::pow(u, 4));
  EXPECT_NEAR(bend, eb, 1e-12 * eb);
  EXPECT_NEAR(shear, F * (L - c) / 4 / (kKappa * G * A), 1e-12 * shear);
  EXPECT_NEAR(bend, F * std::pow(L, 3) / (48 * E * I), 0.01 * bend);  // c/L = 4 %: O(c^2/L^2)
}

// A pinned plate and a roller plate hinged at their centres: the reactions of each plate sum to
// the statics value and have no moment about the plate's centre (theta is free), to the static
// solve's residual; so the cut resultants are those of supports at the centres.
TEST(Bearing, DemPlateReactionPassesThroughItsCentre) {
  const Scene s = parse_scene(beam_toml(6.0, 0.6, 0.3, 0.12, 5.88, 0.12, kUniform), "ss");
  const dem::Model m = dem::build_model(s, 0.715);
  ASSERT_FALSE(m.ties.empty());
  const Eigen::VectorXd u = dem::solve_static(m);
  const Eigen::VectorXd r = dem::assemble_stiffness(m) * u - m.f_ext;  // support reactions
  const double q = 20e3, W = 6.0;
  for (const Bearing& b : s.bearings) {
    double fy = 0, mom = 0, fx = 0;
    for (int k : dem::bearing_particles(m.particles, s, b)) {
      fx += r[3 * k];
      fy += r[3 * k + 1];
      mom += r[3 * k + 1] * (m.particles.x[k] - b.at);
    }
    EXPECT_NEAR(fy, q * W / 2, 1e-7 * q * W) << b.at;  // symmetric: R = q W / 2 each
    EXPECT_NEAR(mom, 0.0, 1e-7 * q * W * b.width) << b.at;
    if (b.holds == SupportKind::roller_x) {
      EXPECT_NEAR(fx, 0.0, 1e-7 * q * W);
    }
  }
  // Every particle on a rotating plate moves with it: u_y linear in x through 0 at the centre.
  const Bearing& left = s.bearings[0];
  const auto ks = dem::bearing_particles(m.particles, s, left);
  ASSERT_EQ(ks.size(), 3u);  // x = 0.06, 0.12, 0.18
  EXPECT_EQ(u[3 * ks[1] + 1], 0.0);
  EXPECT_NEAR(u[3 * ks[0] + 1], -u[3 * ks[2] + 1], 1e-12 * std::abs(u[3 * ks[2] + 1]));
  EXPECT_NE(u[3 * ks[0] + 1], 0.0);  // it does rotate
}

// A plate that only rolls, or a pinned rotating plate alone (it turns with the body), leaves a
// mechanism; a fixed plate alone or two points do not.
TEST(Bearing, MechanismCheck) {
  const std::string head = "[geometry]\nwidth = 6\nheight = 0.6\nthickness = 0.3\n[material]\n"
                           "young = 30e9\npoisson = 0.25\n[supports]\n";
  const std::string tail = kUniform + "[dem]\npacking = \"square\"\nspacing = 0.06\nlambda = 1\n";
  auto plate = [](const std::string& holds, double at, double w) {
    return "[[supports.bearing]]\nedge = \"bottom\"\nat = " + std::to_string(at) +
           "\nwidth = " + std::to_string(w) + "\nholds = \"" + holds + "\"\n";
  };
  const std::pair<std::string, std::string> bad[] = {
      {plate("roller_x", 3, 0.12), "translation in x"},
      {plate("pinned", 3, 0.12), "rotation"},
      {plate("pinned", 3, 0), "rotation"},
      {plate("roller_x", 1, 0) + plate("roller_x", 5, 0), "translation in x"},
  };
  for (const auto& [sup, needle] : bad) {
    try {
      parse_scene(head + sup + tail, "m.toml");
      ADD_FAILURE() << sup;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(parse_scene(head + plate("fixed", 3, 0.12) + tail, "m.toml"));
  EXPECT_NO_THROW(parse_scene(head + plate("pinned", 0, 0) + plate("roller_x", 6, 0) + tail, "m"));
  // The DEM's own check agrees on the fixed plate (its particles hold their rotations).
  const Scene s = parse_scene(head + plate("fixed", 3, 0.12) + tail, "m.toml");
  EXPECT_NO_THROW(dem::build_model(s, 1.0));
}

// The FEM mesh has lines at every plate's and patch's ends (a face is either on the stretch or
// off it) and, without bearings, is the old about-square mesh.
TEST(Bearing, MeshLinesAtPlateEnds) {
  const std::string patch = "[[loads.patch]]\nedge = \"top\"\nat = 3\nwidth = 0.18\n"
                            "line_load = [0.0, -1e5]\n";
  const Scene s = parse_scene(beam_toml(6.0, 0.6, 0.3, 0.12, 5.88, 0.12, patch), "ss");
  const auto steps = fem_mesh_steps(s);
  std::vector<double> x{0.0};
  for (double d : steps[0]) x.push_back(x.back() + d);
  for (double want : {0.06, 0.18, 2.91, 3.09, 5.82, 5.94, 6.0}) {
    bool found = false;
    for (double v : x) found |= std::abs(v - want) < 1e-12;
    EXPECT_TRUE(found) << want;
  }
  for (double d : steps[0]) EXPECT_LE(d, 0.6 * 1.5) << "cells about as wide as the depth";
  EXPECT_EQ(steps[1].size(), 1u);
  Scene plain = s;
  plain.bearings.clear();
  plain.patches.clear();
  EXPECT_EQ(fem_mesh_steps(plain)[0].size(), 10u);  // 6 / 0.6, as FemSettings::dofs_at assumes
  EXPECT_DOUBLE_EQ(fem_dofs_at(plain, 2, 3), FemSettings::dofs_at(plain.geometry, 2, 3));
}

// The DEM's patch forces add up to the patch total and, with the patch ends on tributary
// boundaries (3 spacings, centred on a particle), have its centroid.
TEST(Bearing, DemPatchLoadTotalAndCentroid) {
  const std::string patch = "[[loads.patch]]\nedge = \"top\"\nat = 3\nwidth = 0.18\n"
                            "total_force = [0.0, -30e3]\n";
  const Scene s = parse_scene(beam_toml(6.0, 0.6, 0.3, 0.12, 5.88, 0.12, patch), "ss");
  const dem::Model m = dem::build_model(s, 0.715);
  double fy = 0, mx = 0;
  for (int k = 0; k < m.particles.size(); ++k) {
    fy += m.f_ext[3 * k + 1];
    mx += m.f_ext[3 * k + 1] * m.particles.x[k];
  }
  EXPECT_NEAR(fy, -30e3, 1e-9);
  EXPECT_NEAR(mx / fy, 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.total_load().y, -30e3);
}

// A point support in plane elasticity: the body sinks into it without bound. Flamant's half-plane
// under a point force R (plane stress, thickness b) has u_y(r) = (2 R / (pi E b)) ln(d / r) + C,
// so each halving of h lets the body settle by (2 R / (pi E b)) ln 2 more at the point: every
// displacement measured from the supports (the midspan deflection) grows by that much per level
// and never converges. Displacement differences away from the points do converge (the midspan
// relative to the axis above a support), as does a section resultant (statics).
TEST(Bearing, FemPointSupportsSettleWithoutBound) {
  Scene s = parse_scene(beam_toml(6.0, 0.6, 0.3, 0.12, 5.88, 0.0, kUniform), "pt");
  fem::SolveOptions o;
  const double R = 60e3, Eb = 30e9 * 0.3, step = 2 * R / (M_PI * Eb) * std::log(2.0);
  std::vector<double> mid, rel, v;
  for (int level = 1; level <= 4; ++level) {
    const fem::LevelSolution ls = fem::solve_level(s, level, o);
    mid.push_back(ls.sampler.displacement(3.0, 0.3)[1]);
    rel.push_back(mid.back() - ls.sampler.displacement(0.12, 0.3)[1]);
    v.push_back(ls.sampler.section_at_x(1.5).V);
  }
  // The last increments tend to the half-plane's ln 2 step (within 5 %: the next terms of the
  // expansion, O(h), are of that order at level 4).
  EXPECT_NEAR(mid[2] - mid[3], step, 0.05 * step);
  EXPECT_NEAR(mid[1] - mid[2], step, 0.05 * step);
  // Relative to the axis above the support it converges: the changes shrink at least 2-fold.
  EXPECT_LT(std::abs(rel[3] - rel[2]), 0.5 * std::abs(rel[2] - rel[1]));
  EXPECT_LT(std::abs(rel[3] - rel[2]), 0.1 * step);
  // Statics at x = 1.5: V = R - q x = 30 kN, to the cut integral's discretisation error.
  EXPECT_NEAR(std::abs(v[3]), 30e3, 0.01 * 30e3);
}

// The bad-input catalogue of bearings and patches: one line naming the entry, key and reason.
TEST(Bearing, BadInputNamesTheEntry) {
  const std::string b0 = "[[supports.bearing]]\nedge = \"bottom\"\nat = 0.12\nwidth = 0.12\n"
                         "holds = \"pinned\"\n";
  const std::string b1 = "[[supports.bearing]]\nedge = \"bottom\"\nat = 5.88\nwidth = 0.12\n"
                         "holds = \"roller_x\"\n";
  const std::string head = "[geometry]\nwidth = 6\nheight = 0.6\nthickness = 0.3\n[material]\n"
                           "young = 30e9\npoisson = 0.25\n";
  const std::string dem = "[dem]\npacking = \"square\"\nspacing = 0.06\nlambda = 1\n";
  const std::pair<std::string, std::string> bad[] = {
      {head + "[supports]\nbottom = \"fixed\"\n" + b0 + kUniform + dem,
       "supports.bearing[0].edge: the bottom edge is supported as a whole"},
      {head + b0 + b0 + kUniform + dem, "supports.bearing[1].at: overlaps supports.bearing[0]"},
      {head + "[[supports.bearing]]\nedge = \"bottom\"\nat = 0.01\nwidth = 0.12\nholds = "
              "\"pinned\"\n" + b1 + kUniform + dem,
       "supports.bearing[0].at: puts [-0.05, 0.07] m outside the bottom edge"},
      {head + "[[supports.bearing]]\nedge = \"bottom\"\nat = 3\nwidth = 0.12\nholds = "
              "\"roller_y\"\n" + b1 + kUniform + dem,
       "supports.bearing[0].holds: a plate on the bottom edge is fixed, pinned or rolls"},
      {head + "[[supports.bearing]]\nedge = \"middle\"\nat = 3\nholds = \"pinned\"\n" + kUniform +
           dem,
       "supports.bearing[0].edge: unknown value \"middle\""},
      {head + b0 + b1 + kUniform + "[dem]\npacking = \"square\"\nspacing = 0.06\nlambda = 1\n"
                                    "solver = \"explicit\"\n",
       "dem.solver: explicit dynamics cannot take the rotating bearing plate supports.bearing[0]"},
      {head + b0 + b1 + kUniform + "[dem]\npacking = \"square\"\nspacing = 0.06\nlambda = 1\n"
                                    "static_solver = \"amg\"\n",
       "dem.static_solver: \"amg\" cannot take the rotating bearing plate supports.bearing[0]"},
      {head + b0 + b1 + "[[loads.patch]]\nedge = \"top\"\nat = 3\nwidth = 0\n"
                        "line_load = [0, -1]\n" + dem,
       "loads.patch[0].width: must be > 0"},
      {head + b0 + b1 + "[[loads.patch]]\nedge = \"bottom\"\nat = 0.12\nwidth = 0.06\n"
                        "line_load = [0, -1]\n" + dem,
       "loads.patch[0].at: overlaps supports.bearing[0]"},
      {head + "[supports]\nleft = \"fixed\"\n[[loads.patch]]\nedge = \"left\"\nat = 0.3\n"
              "width = 0.1\nline_load = [1, 0]\n" + dem,
       "loads.patch[0].edge: the edge is fixed"},
      {"analytic = \"simply_supported\"\n" + head + "[supports]\nleft = \"fixed\"\n" + kUniform +
           dem,
       "analytic: simply_supported: needs bearings only"},
      {head + b0 + b1 + kUniform + dem + "[[supports.bearing]]\n", "supports.bearing[2].edge: missing"},
  };
  for (const auto& [text, needle] : bad) {
    try {
      parse_scene(text, "b.toml");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

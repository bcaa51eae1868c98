// The consistent particle stress, its tiles and windows (dem/stress.h), the FEM window averages
// (compare/fields.h), extremes where they are, particle-size families and the DEM's warnings.
// Values asserted: tile areas by hand, the stress-volume identity against closed-form statics
// and the DEM's own reactions, translation invariance of whole-cell windows, exact integrals
// of polynomials.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare/studies/family.h"
#include "compare/fields.h"
#include "dem/diagnostics.h"
#include "dem/model.h"
#include "dem/policy.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

Scene column(Packing pk) {
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/axial_mesh2.toml");
  s.dem.packing = pk;
  s.dem.lambdas = {0.715};
  return s;
}

// Sum over particles of V_p sigma_p (full tensor xx, xy, yx, yy) [N m].
std::array<double, 4> volume_sum(const Model& m, const Result& r) {
  std::array<double, 4> t{0, 0, 0, 0};
  for (int k = 0; k < m.particles.size(); ++k) {
    const double V = m.tiles.area[k] * m.thickness;
    t[0] += V * r.consistent.xx[k];
    t[1] += V * r.consistent.xy[k];
    t[2] += V * r.consistent.yx[k];
    t[3] += V * r.consistent.yy[k];
  }
  return t;
}

// Sum of x (x) R over the reactions R = K u - f_ext of the held translations, each at its
// particle's centre (in these scenes every held particle's centre lies on its supported edge).
std::array<double, 4> reaction_moments(const Model& m, const Eigen::VectorXd& u) {
  Eigen::VectorXd ku;
  internal_forces(m, u, ku);
  std::array<double, 4> t{0, 0, 0, 0};
  for (int k = 0; k < m.particles.size(); ++k) {
    const double rx = m.held[3 * k] ? ku[3 * k] - m.f_ext[3 * k] : 0.0;
    const double ry = m.held[3 * k + 1] ? ku[3 * k + 1] - m.f_ext[3 * k + 1] : 0.0;
    const double x = m.particles.x[k], y = m.particles.y[k];
    t[0] += x * rx;
    t[1] += x * ry;
    t[2] += y * rx;
    t[3] += y * ry;
  }
  return t;
}

}  // namespace

// Power cells tile the body: their areas add up to W H. By hand for the square packing (r =
// s/2): interior cells s^2, edge cells s^2 / 2, corner cells s^2 / 4. Mesh 2: the small disc
// (rho = 0.4 r) at distance d = sqrt(2) r from its four big neighbours has its faces where the
// powers are equal, t = (d^2 + rho^2 - r^2) / (2 d) = 1.16 r / (2 sqrt 2) from its centre, so
// its cell is a square of inradius t, area 4 t^2; an interior big cell is s^2 - 4 t^2.
TEST(Tiles, PowerCellsTileTheBody) {
  for (Packing pk : {Packing::square, Packing::square_centered, Packing::hexagonal})
    for (double H : {2.0, 1.0, 0.6}) {
      const Particles p = make_packing(pk, {1.0, H, 1.0}, 0.1);
      const Tiles t = power_tiles(p, {1.0, H, 1.0});
      double sum = 0;
      for (double a : t.area) {
        EXPECT_GT(a, 0.0);
        sum += a;
      }
      EXPECT_NEAR(sum, H, 1e-12 * H) << packing_name(pk) << " H " << H;
    }
  const double s = 0.1, r = 0.05;
  const Particles sq = make_packing(Packing::square, {1.0, 2.0, 1.0}, s);
  const Tiles ts = power_tiles(sq, {1.0, 2.0, 1.0});
  for (int k = 0; k < sq.size(); ++k) {
    const bool ex = sq.x[k] < 1e-9 || sq.x[k] > 1 - 1e-9, ey = sq.y[k] < 1e-9 || sq.y[k] > 2 - 1e-9;
    EXPECT_NEAR(ts.area[k], s * s / ((ex ? 2 : 1) * (ey ? 2 : 1)), 1e-15) << k;
  }
  const Particles sc = make_packing(Packing::square_centered, {1.0, 2.0, 1.0}, s);
  const Tiles tc = power_tiles(sc, {1.0, 2.0, 1.0});
  const double d = std::sqrt(2.0) * r, rho = 0.4 * r;
  const double tt = (d * d + rho * rho - r * r) / (2 * d);
  const int interior_big = 11 * 10 + 5;  // (0.5, 1.0)
  ASSERT_NEAR(sc.x[interior_big], 0.5, 1e-12);
  ASSERT_NEAR(sc.y[interior_big], 1.0, 1e-12);
  EXPECT_NEAR(tc.area[interior_big], s * s - 4 * tt * tt, 1e-15);
  EXPECT_NEAR(tc.area.back(), 4 * tt * tt, 1e-15);
}

// The stress-volume identity (dem/README.md, "Stress"): in static equilibrium
// sum_p V_p sigma_p = sum over external forces of x (x) F, loads at the centroids of their
// tributary segments, reactions at the supported points. Against closed-form statics where it
// exists: the column's top load F at y = H gives sum V sigma_yy = -F H (the reactions sit at
// y = 0), sum V sigma_yx = 0 (no horizontal load; reactions at y = 0) and, by the packing's
// symmetry about x = W/2 (each half carries F/2), sum V sigma_xy = -F W/2 + (W/2) F = 0. The
// beam: the top load's first moment is -q L^2 / 2 (xy) and -q L H (yy), plus the DEM's own
// reactions. Round-off: 1e-9 of F H.
TEST(StressVolume, ColumnBeamAndRandomLoad) {
  {
    const Scene s = column(Packing::square_centered);
    const Model m = build_model(s, 0.715);
    const Result r = post_process(m, solve_static(m));
    const auto t = volume_sum(m, r);
    const double F = 15e6, H = 2.0, scale = F * H;
    EXPECT_NEAR(t[3], -F * H, 1e-9 * scale);
    EXPECT_NEAR(t[2], 0.0, 1e-9 * scale);
    EXPECT_NEAR(t[1], 0.0, 1e-9 * scale);
    // Mean over the body: -F / (W b) = -15 MPa exactly.
    double V = 0;
    for (double a : m.tiles.area) V += a * m.thickness;
    EXPECT_NEAR(t[3] / V, -15e6, 1e-9 * 15e6);
  }
  {
    const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
    const Model m = build_model(s, 0.715);
    const Eigen::VectorXd u = solve_static(m);
    const Result r = post_process(m, u);
    const auto t = volume_sum(m, r);
    const auto R = reaction_moments(m, u);
    const double q = 250e3, L = 6.0, H = 1.0, scale = q * L * L;
    EXPECT_NEAR(t[0], R[0], 1e-9 * scale);
    EXPECT_NEAR(t[1], -q * L * L / 2 + R[1], 1e-9 * scale);
    EXPECT_NEAR(t[2], R[2], 1e-9 * scale);
    EXPECT_NEAR(t[3], -q * L * H + R[3], 1e-9 * scale);
    EXPECT_NEAR(t[1], 0.0, 1e-9 * scale);  // symmetric reactions q L / 2 each
  }
  {  // Random forces at random particles of the beam, applied at their centres.
    const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
    Model m = build_model(s, 0.715);
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> pick(0, m.particles.size() - 1);
    std::uniform_real_distribution<double> f(-1e5, 1e5);
    m.f_ext.setZero();
    m.loads.clear();
    std::array<double, 4> expected{0, 0, 0, 0};
    for (int n = 0; n < 40; ++n) {
      const int k = pick(rng);
      if (m.held[3 * k]) continue;
      const double fx = f(rng), fy = f(rng), x = m.particles.x[k], y = m.particles.y[k];
      m.f_ext[3 * k] += fx;
      m.f_ext[3 * k + 1] += fy;
      m.loads.push_back({k, fx, fy, x, y});
      expected[0] += x * fx;
      expected[1] += x * fy;
      expected[2] += y * fx;
      expected[3] += y * fy;
    }
    const Eigen::VectorXd u = solve_static(m);
    const Result r = post_process(m, u);
    const auto t = volume_sum(m, r);
    const auto R = reaction_moments(m, u);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(t[c], expected[c] + R[c], 1e-9 * 40 * 1e5 * 6) << c;
  }
}

// The identity holds with bearings too, where a plate's particles are tied (their constraint
// forces are reactions): the simply supported beam on two bottom plates, 20 kN/m on the top
// edge of the 6 m x 0.6 m beam. Every reaction acts at y = 0, so sum V sigma_yy = -q W H and
// sum V sigma_yx = 0 by statics alone; sum V sigma_xy = -q W^2 / 2 + sum x R_y with the
// symmetric reactions q W / 2 at x = 0.12 and 5.88 (plates about their centres): zero.
TEST(StressVolume, BeamOnBearingPlates) {
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/simply_supported.toml");
  const Model m = build_model(s, 0.715);
  ASSERT_FALSE(m.ties.empty());
  const Result r = post_process(m, solve_static(m));
  const auto t = volume_sum(m, r);
  const double q = 20e3, W = 6.0, H = 0.6, scale = q * W * W;  // q in N/m of edge
  EXPECT_NEAR(t[3], -q * W * H, 1e-8 * scale);
  EXPECT_NEAR(t[2], 0.0, 1e-8 * scale);
  EXPECT_NEAR(t[1], -q * W * W / 2 + 0.12 * q * W / 2 + 5.88 * q * W / 2, 1e-8 * scale);
}

// Eq. (10) as printed is kept beside the consistent stress: an interior particle's bond part is
// the same, only the volume differs (pi r^2 b against its tile), so the two differ by exactly
// the ratio of the volumes there.
TEST(StressVolume, InteriorParticleDiffersFromEq10ByTheVolumeOnly) {
  const Scene s = column(Packing::square);
  const Model m = build_model(s, 0.715);
  const Result r = post_process(m, solve_static(m));
  const int k = 11 * 10 + 5;  // (0.5, 1.0), interior
  const double ratio = M_PI * 0.05 * 0.05 / m.tiles.area[k];
  EXPECT_NEAR(r.consistent.yy[k], r.stress.yy[k] * ratio, 1e-9 * std::abs(r.stress.yy[k]));
}

// Whole-cell windows are invariant under the lattice's translations: under an affine
// displacement u = (e x, g x) (every bond of a kind strained alike) every interior window of
// mesh 2 reads the same stress, to round-off, whatever the split of a cell between the big and
// the small discs; eq. (10) per particle does not (the two kinds read differently).
TEST(Windows, InteriorWindowsReadOneStressUnderUniformStrain) {
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  const Model m = build_model(s, 0.715);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(m.dofs());
  for (int k = 0; k < m.particles.size(); ++k) {
    u[3 * k] = 1e-4 * m.particles.x[k];
    u[3 * k + 1] = 3e-5 * m.particles.x[k];
  }
  Model free = m;
  std::fill(free.held.begin(), free.held.end(), 0);  // no reactions: bond forces only
  free.loads.clear();
  const Result r = post_process(free, u);
  const auto cell = primitive_cell(m);
  EXPECT_NEAR(cell[0], 0.1, 1e-15);
  EXPECT_NEAR(cell[1], 0.1, 1e-12);
  const auto w = coarse_windows(free, 2 * cell[0], 2 * cell[1]);
  const auto ws = window_stress(free, r.consistent, w);
  int interior = 0, first = -1;
  for (size_t i = 0; i < w.size(); ++i) {
    if (w[i].x0 <= 1e-9 || w[i].y0 <= 1e-9 || w[i].x1 >= 6 - 1e-9 || w[i].y1 >= 1 - 1e-9)
      continue;
    if (first < 0) first = static_cast<int>(i);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(ws[i][c], ws[first][c], 1e-9 * std::abs(ws[first][0])) << i << " " << c;
    ++interior;
  }
  EXPECT_EQ(interior, 57 * 7);  // centres x = 0.2 .. 5.8, y = 0.2 .. 0.8
  // Per particle the big and the small discs differ by far more.
  const int big = 61 * 5 + 30, small = 61 * 11 + 60 * 5 + 30;
  EXPECT_GT(std::abs(r.consistent.xx[big] - r.consistent.xx[small]),
            0.1 * std::abs(r.consistent.xx[big]));
}

// The fibre band (compare/fields.h, fibre_band) under the section policy, derived by hand for
// the square packing (mesh 1). Under u = (e x, 0), theta = 0, only the row bonds carry force,
// each w_k EA e with the row's weight w_k (edge rows 1/2 - delta, next rows 1 + delta, the rest
// 1); a particle's consistent stress is sum arm F / (b |T_p|) with arms s/2 to its two bonds'
// contact points: s w_k EA e / (b |T_p|). Interior tiles are s^2 and edge tiles s^2 / 2, so
// with sigma_0 = EA e / (b s) the edge row reads 2 (1/2 - delta) sigma_0 on its half tile and
// the next row (1 + delta) sigma_0. The band, 1.5 s deep, averages
// ((1 - 2 delta) s/2 + (1 + delta) s) / (1.5 s) = 1 of sigma_0, the interior window's value,
// whatever delta is; the one-cell edge window (s deep: the edge row's half tile and half the
// next row's) reads ((1 - 2 delta) + (1 + delta)) / 2 = 1 - delta / 2. Mesh 2 adds diagonal
// bonds, unweighted: the band holds the edge row's tiles, the small discs between it and the
// next row, the next row's tiles and half the small discs' tiles below, i.e. 1.5 cells of
// every bond end (each small tile's four diagonal ends carry equal moments under this field),
// so it reads the interior value too. Round-off: sums of O(100) terms, 1e-9 relative.
TEST(Windows, FibreBandReadsTheLatticeStressUnderTheSectionPolicy) {
  for (const char* pk : {"square", "square_centered"}) {
    SCOPED_TRACE(pk);
    Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml",
                         {{"dem.packing", std::string("\"") + pk + "\""},
                          {"dem.calibration", "\"section\""}});
    resolve_calibration(s, "");
    const double delta = s.dem.edge_delta[0];
    ASSERT_GT(delta, 0.05);  // (2 + lambda^2) N / (24 (N - 1)) = 0.130 for mesh 1, 10 rows
    const Model m = build_model(s, s.dem.lambda());
    Eigen::VectorXd u = Eigen::VectorXd::Zero(m.dofs());
    for (int k = 0; k < m.particles.size(); ++k) u[3 * k] = 1e-4 * m.particles.x[k];
    Model free = m;
    std::fill(free.held.begin(), free.held.end(), 0);  // bond forces only
    free.loads.clear();
    const Result r = post_process(free, u);
    const auto cell = primitive_cell(m);
    const auto w = coarse_windows(free, 2 * cell[0], 2 * cell[1]);
    const auto ws = window_stress(free, r.consistent, w);
    const Particles& p = m.particles;
    auto find = [&](double x, double y) {
      for (size_t i = 0; i < w.size(); ++i)
        if (std::abs(p.x[w[i].centre] - x) < 1e-9 && std::abs(p.y[w[i].centre] - y) < 1e-9)
          return static_cast<int>(i);
      return -1;
    };
    const int inner = find(3.0, 0.5), top = find(3.0, 1.0), bottom = find(3.0, 0.0);
    ASSERT_GE(inner, 0);
    ASSERT_GE(top, 0);
    ASSERT_GE(bottom, 0);
    const double sigma = ws[inner][0];
    ASSERT_GT(sigma, 0);
    for (int edge : {top, bottom}) {
      const Window band = compare::fibre_band(free, w[edge].centre);
      EXPECT_NEAR(band.y1 - band.y0, 1.5 * cell[1], 1e-12);
      const auto b = window_stress(free, r.consistent, {band}).front();
      EXPECT_NEAR(b[0], sigma, 1e-9 * sigma);
      if (std::string(pk) == "square")
        EXPECT_NEAR(ws[edge][0], (1 - 0.5 * delta) * sigma, 1e-9 * sigma);
      else  // the one-cell window misses delta / 2 of the row bonds' share: below the interior
        EXPECT_LT(ws[edge][0], (1 - 0.05 * delta) * sigma);
    }
  }
}

// The FEM window average is exact for the Q_p interpolant: a cell field holding the polynomial
// sigma_xx = x^2 y, sigma_yy = x y^2, tau = 1 + x at its Gauss points (degree 2, four cells of
// the unit square) averaged over [0.2, 0.9] x [0.1, 0.7] gives the integrals by hand:
// mean x^2 y = ((0.9^3 - 0.2^3)/3)((0.7^2 - 0.1^2)/2) / (0.7 * 0.6), etc.
TEST(Windows, FemBoxAverageIsExactForTheInterpolant) {
  fem::CellField f;
  f.degree = 2;
  const double g = std::sqrt(0.6);
  f.nodes = {0.5 * (1 - g), 0.5, 0.5 * (1 + g)};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const std::array<double, 4> b{0.5 * i, 0.5 * (i + 1), 0.5 * j, 0.5 * (j + 1)};
      f.box.push_back(b);
      std::vector<double> v(fem::kComponents * 9);
      for (int bb = 0; bb < 3; ++bb)
        for (int a = 0; a < 3; ++a) {
          const double x = b[0] + 0.5 * f.nodes[a], y = b[2] + 0.5 * f.nodes[bb];
          v[fem::kSxx * 9 + a + 3 * bb] = x * x * y;
          v[fem::kSyy * 9 + a + 3 * bb] = x * y * y;
          v[fem::kSxy * 9 + a + 3 * bb] = 1 + x;
        }
      f.values.insert(f.values.end(), v.begin(), v.end());
    }
  const compare::BoxAverager avg(f);
  const auto m = avg.average(0.2, 0.9, 0.1, 0.7);
  const double A = 0.7 * 0.6;
  const double ix2 = (std::pow(0.9, 3) - std::pow(0.2, 3)) / 3, ix = (0.81 - 0.04) / 2;
  const double iy2 = (std::pow(0.7, 3) - std::pow(0.1, 3)) / 3, iy = (0.49 - 0.01) / 2;
  EXPECT_NEAR(m[0], ix2 * iy / A, 1e-14);
  EXPECT_NEAR(m[1], ix * iy2 / A, 1e-14);
  EXPECT_NEAR(m[2], (0.7 + ix) * 0.6 / A, 1e-14);
}

// Extremes where they are, on the fixed beam. Independent facts: the largest |M| of a clamped
// beam under a uniform load is at the clamps (q L^2 / 12 against q L^2 / 24 at midspan), so in
// both methods sigma_x,max sits at a top corner and sigma_x,min at a bottom corner; the beam is
// symmetric, so places that differ are mirror images holding the same values ("twin"). And the
// bookkeeping: "yes" means the same particle, a twin means equal values both ways.
TEST(Extremes, FixedBeamBendingExtremesSitAtTheClamps) {
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  s.fem.refinements = 3;
  s.fem.refinements_given = true;
  const compare::CaseComparison c = compare::compare_case(s, 0.715, {});
  ASSERT_FALSE(c.extremes.empty());
  int checked = 0;
  for (const auto& e : c.extremes) {
    if (e.same_place == "yes") EXPECT_EQ(e.dem_at.particle, e.fem_at.particle) << e.metric;
    if (e.same_place == "twin") {
      EXPECT_NEAR(e.fem_at_dem, e.fem, 1e-6 * std::abs(e.fem)) << e.metric;
      EXPECT_NEAR(e.dem_at_fem, e.dem, 1e-6 * std::abs(e.dem)) << e.metric;
    }
    EXPECT_EQ(c.dem_verdicts.at(e.metric).location.particle, e.dem_at.particle);
    EXPECT_EQ(c.fem_verdicts.at(e.metric).location.particle, e.fem_at.particle);
    if (e.metric != "sx_max_mpa" && e.metric != "sx_min_mpa") continue;
    const double y = e.metric == "sx_max_mpa" ? 1.0 : 0.0;
    for (const Location& l : {e.dem_at, e.fem_at}) {
      EXPECT_TRUE(std::abs(l.x) < 1e-9 || std::abs(l.x - 6.0) < 1e-9) << e.metric << " x " << l.x;
      EXPECT_NEAR(l.y, y, 1e-9) << e.metric;
    }
    EXPECT_NE(e.same_place, "no") << e.metric;
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

// A family trend that grows with changes that do not shrink is singular in particle size and
// its gates are skipped; a converging one is not flagged. Values: the FEM's paired sigma_x,max
// of the issue (5.48, 6.54, 7.88 MPa at spacings 0.1, 0.05, 0.025: changes 1.06, 1.34, order
// < 0) and the DEM deflection (0.398, 0.437, 0.458 mm: changes 0.039, 0.021, order 0.86).
TEST(Family, GrowingTrendIsSingularConvergingOneIsNot) {
  std::vector<compare::CaseComparison> cases(3);
  const double sp[3] = {0.1, 0.05, 0.025}, sx[3] = {5.48, 6.54, 7.88}, uy[3] = {0.398, 0.437, 0.458};
  for (int k = 0; k < 3; ++k) {
    auto& c = cases[k];
    c.scene.family = "beam";
    c.scene.dem.spacing = sp[k];
    c.has_fem = true;
    fem::ConvergedMetric fm;
    fm.value = sx[k];
    c.fem.metrics["sx_max_mpa"] = fm;
    c.fem_verdicts["sx_max_mpa"] = Verdict::converged_within(1e-4);
    c.dem_metrics["uy_max_mm"] = uy[k];
    c.dem_verdicts["uy_max_mm"] = Verdict::exact_value();
    Gate g;
    g.metric = "sx_max_mpa";
    c.gates.push_back({g, 1.0, true, false, ""});
  }
  const auto trends = compare::particle_size_families(cases);
  bool saw_sx = false, saw_uy = false;
  for (const auto& t : trends) {
    if (t.metric == "sx_max_mpa" && t.side == "fem") {
      saw_sx = true;
      EXPECT_TRUE(t.singular);
      EXPECT_LT(t.order, 0.3);
      EXPECT_NEAR(t.exponent, std::log(7.88 / 6.54) / std::log(0.5), 1e-12);
    }
    if (t.metric == "uy_max_mm" && t.side == "dem") {
      saw_uy = true;
      EXPECT_FALSE(t.singular);
      EXPECT_NEAR(t.order, std::log(0.039 / 0.021) / std::log(2.0), 1e-9);
    }
  }
  EXPECT_TRUE(saw_sx && saw_uy);
  for (const auto& c : cases) {
    EXPECT_EQ(c.fem_verdicts.at("sx_max_mpa").status, Status::singular);
    EXPECT_EQ(c.dem_verdicts.at("uy_max_mm").status, Status::exact);
    EXPECT_TRUE(c.gates[0].skipped);
  }
}

// Warnings where the DEM is out of its depth: 3 rows across the depth (H = 1, spacing 0.5:
// rows at 0, 0.5, 1), lambda >= 1 (h = 2 lambda r >= l = 2 r), lambda below 0.5; none for the
// shipped fixed beam (11 rows, lambda 0.715, centres spanning the body).
TEST(Warnings, FewRowsAndDeepBondsAreSaid) {
  Scene s = test::fixed_beam_scene(0.5);
  s.dem.packing = Packing::square;
  const Model m = build_model(s, 0.715);
  EXPECT_EQ(rows_across_shorter_side(m), 3);
  auto has = [](const std::vector<std::string>& w, const char* part) {
    for (const auto& l : w)
      if (l.find(part) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has(warnings(s, m, 0.715), "only 3 particle rows"));
  const Model deep = build_model(test::fixed_beam_scene(0.1), 1.0);
  EXPECT_TRUE(has(warnings(test::fixed_beam_scene(0.1), deep, 1.0), "as deep as long"));
  const Model thin = build_model(test::fixed_beam_scene(0.1), 1e-4);
  EXPECT_TRUE(has(warnings(test::fixed_beam_scene(0.1), thin, 1e-4), "below the range"));
  const Scene fb = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  EXPECT_TRUE(warnings(fb, build_model(fb, 0.715), 0.715).empty());
}

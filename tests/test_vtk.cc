// VTK output: the files' structure and values read back from the bytes (the suite writes VTK XML
// without the VTK library; tests/vtk_open.py opens every output kind with VTK's own readers,
// under ParaView's or VTK's Python).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>

#include "compare/compare.h"
#include "dem/run.h"
#include "dem/vtk_output.h"

#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;
namespace fs = std::filesystem;

namespace {

using test::fresh_dir;
using test::slurp;

// An appended array of a VTK XML file: the offset attribute of the DataArray named `name`
// (the nth of that name) counts from the byte after the '_' that opens the appended block, where
// a UInt64 byte count precedes the raw values (VTK file formats, "appended data").
template <class T>
std::vector<T> appended(const std::string& file, const std::string& name, int nth = 0) {
  const std::regex re("Name=\"" + name + "\"[^>]*offset=\"([0-9]+)\"");
  auto it = std::sregex_iterator(file.begin(), file.end(), re);
  for (int k = 0; k < nth && it != std::sregex_iterator(); ++k) ++it;
  if (it == std::sregex_iterator()) return {};
  const size_t start = file.find("<AppendedData encoding=\"raw\">");
  const size_t base = file.find('_', start) + 1 + std::stoull((*it)[1]);
  uint64_t bytes = 0;
  std::memcpy(&bytes, file.data() + base, sizeof bytes);
  std::vector<T> v(bytes / sizeof(T));
  std::memcpy(v.data(), file.data() + base + sizeof bytes, bytes);
  return v;
}

long attribute(const std::string& file, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(file, m, std::regex(name + "=\"([0-9]+)\""))) return -1;
  return std::stol(m[1]);
}

}  // namespace

TEST(Vtk, StaticRunWritesParticlesAndBonds) {
  const fs::path dir = fresh_dir("bbm_vtk_static_");
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  DemRunOptions o;
  o.vtk_dir = dir.string();
  const DemRun run = run_dem(s, 0.715, o);
  ASSERT_EQ(run.files.size(), 1u);
  const std::string f = slurp(run.files[0]);
  const long n = run.result.particles, nb = run.result.bond_count;
  ASSERT_LE(n, kDiscParticlesUpTo);
  EXPECT_EQ(attribute(f, "NumberOfPoints"), n * (1 + kDiscSides));  // centres, then corners
  EXPECT_EQ(attribute(f, "NumberOfVerts"), 0);
  EXPECT_EQ(attribute(f, "NumberOfPolys"), n);  // a disc per particle
  EXPECT_EQ(attribute(f, "NumberOfLines"), nb);
  for (const char* a : {"radius_m", "displacement_m", "rotation_rad", "velocity_m_s",
                        "sigma_xx_Pa", "sigma_yy_Pa", "tau_xy_Pa", "von_mises_Pa",
                        "sigma_xx_eq10_Pa", "sigma_yy_eq10_Pa", "tau_xy_eq10_Pa",
                        "von_mises_eq10_Pa", "sigma_xx_particle_Pa", "window_centre",
                        "cell_kind", "normal_force_N", "shear_force_N", "moment_Nm",
                        "bond_sigma_max_Pa", "bond_sigma_min_Pa", "bond_tau_Pa", "broken",
                        "offset_m"})
    EXPECT_NE(f.find(std::string("Name=\"") + a + "\""), std::string::npos) << a;
  // Values survive exactly (raw binary): point data per point (centre k is point k), cell data
  // per cell in VTK's order, the bonds' lines first, then the particles' polygons.
  const auto disp = appended<double>(f, "displacement_m");
  ASSERT_EQ(disp.size(), 3u * n * (1 + kDiscSides));
  const int k = n / 2;
  EXPECT_EQ(disp[3 * k + 1], run.result.u[3 * k + 1]);
  EXPECT_EQ(appended<double>(f, "radius_m")[nb + k], run.model.particles.r[k]);
  EXPECT_TRUE(std::isnan(appended<double>(f, "radius_m")[0]));  // not a bond's
  // Eq. (10) as printed, beside the window stress, is Result::stress.
  EXPECT_EQ(appended<double>(f, "sigma_xx_eq10_Pa")[nb + k], run.result.stress.xx[k]);
  EXPECT_EQ(appended<double>(f, "tau_xy_eq10_Pa")[nb + k], run.result.stress.txy(k));
  EXPECT_EQ(appended<double>(f, "sigma_yy_particle_Pa")[nb + k], run.result.consistent.yy[k]);
  const auto N = appended<double>(f, "normal_force_N");
  ASSERT_EQ(N.size(), static_cast<size_t>(n + nb));
  EXPECT_EQ(N[7], run.result.bonds.N[7]);
  EXPECT_EQ(N[nb], 0.0);
  const auto kind = appended<int32_t>(f, "cell_kind");
  EXPECT_EQ(kind[nb - 1], 1);
  EXPECT_EQ(kind[nb], 0);
  const auto pts = appended<double>(f, "Points");
  EXPECT_EQ(pts[3 * k], run.model.particles.x[k]);
  EXPECT_EQ(pts[3 * k + 2], 0.0);
  const auto lines = appended<int64_t>(f, "connectivity", 0);
  ASSERT_EQ(lines.size(), 2u * nb);
  EXPECT_EQ(lines[14], run.model.bonds.i[7]);
  EXPECT_EQ(lines[15], run.model.bonds.j[7]);
  // The budget's size model: the file within its 4 KiB head allowance.
  EXPECT_LE(static_cast<size_t>(fs::file_size(run.files[0])), vtp_bytes(n, nb));
  EXPECT_GE(static_cast<size_t>(fs::file_size(run.files[0])), vtp_bytes(n, nb) - 4096);
  // Nothing but the final file is left in the folder.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

// Each particle is a regular 24-gon inscribed in its disc: its area (shoelace over the corners
// read back) is (n / 2 pi) sin(2 pi / n) of pi r^2, the inscribed polygon's exact ratio; and its
// corners lie at the radius from the centre.
TEST(Vtk, DiscsAreInscribedPolygons) {
  const fs::path dir = fresh_dir("bbm_vtk_discs_");
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  DemRunOptions o;
  o.vtk_dir = dir.string();
  const DemRun run = run_dem(s, 0.715, o);
  const std::string f = slurp(run.files.at(0));
  const auto pts = appended<double>(f, "Points");
  const auto conn = appended<int64_t>(f, "connectivity", 1);
  const auto off = appended<int64_t>(f, "offsets", 1);
  const Particles& p = run.model.particles;
  ASSERT_EQ(off.size(), static_cast<size_t>(p.size()));
  const double n = kDiscSides, factor = n / (2 * M_PI) * std::sin(2 * M_PI / n);
  for (int k = 0; k < p.size(); ++k) {
    const int64_t b = k ? off[k - 1] : 0, e = off[k];
    ASSERT_EQ(e - b, kDiscSides);
    double area = 0;
    for (int64_t c = b; c < e; ++c) {
      const int64_t q = conn[c], r = conn[c + 1 < e ? c + 1 : b];
      area += pts[3 * q] * pts[3 * r + 1] - pts[3 * r] * pts[3 * q + 1];
      EXPECT_NEAR(std::hypot(pts[3 * q] - p.x[k], pts[3 * q + 1] - p.y[k]), p.r[k],
                  1e-12 * p.r[k]);
    }
    // Relative 1e-12: the shoelace of 24 products of coordinates ~1 m, differences of ~r^2.
    EXPECT_NEAR(0.5 * area, factor * M_PI * p.r[k] * p.r[k], 1e-9 * p.r[k] * p.r[k]) << k;
  }
}

// The axial column (mesh 1: the square lattice, centres on the outline, 11 x 21 discs, bottom
// row fixed, 15 MN on the top row): statics fixes the window stress of each interior row of
// windows. A window is two cells of s = 2 r each way, so across a row of windows every tile is
// covered twice in width, and the row's windows hold the tile rows j - 1, j, j + 1 at weights
// 1/2, 1, 1/2. Over a row of whole tiles the consistent stress sums to what crosses its faces
// (the stress-volume identity, dem/stress.h): the vertical bonds carry F across each face, so
// sum_p |T_p| sigma_yy,p = -F s / b for a row without loads or reactions. Hence, for rows j = 2
// to 18, sum_i |W_i| sigma_yy(W_i) / sum_i |W_i| = -F / (W b), the applied traction, exactly (to
// round-off: 1e-9 relative, sums of 1.4 MN forces). A single window is not uniform: the edge
// columns are as stiff as the others (the paper's sections) on half a tile.
TEST(Vtk, ColumnWindowRowsCarryTheAppliedTraction) {
  const fs::path dir = fresh_dir("bbm_vtk_column_");
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/axial_mesh1.toml");
  DemRunOptions o;
  o.vtk_dir = (dir / "dem").string();
  fs::create_directories(o.vtk_dir);
  const DemRun run = run_dem(s, 0.85, o);
  const std::string f = slurp(run.files.at(0));
  const double F = s.total_load().y, W = s.geometry.width, H = s.geometry.height;
  const double traction = F / (W * s.geometry.thickness);  // -15 MPa
  const auto syy = appended<double>(f, "sigma_yy_Pa");
  const auto centre = appended<double>(f, "window_centre");
  const Particles& p = run.model.particles;
  const long nb = run.result.bond_count;
  const double sp = 0.1;  // the scene's spacing
  ASSERT_EQ(p.size(), 11 * 21);
  std::map<int, std::pair<double, double>> rows;  // row -> (sum |W| sigma, sum |W|)
  for (int k = 0; k < p.size(); ++k) {
    ASSERT_EQ(centre[nb + k], k);  // one size of disc: each its own window's centre
    const int j = static_cast<int>(std::lround(p.y[k] / sp));
    const double w = (std::min(p.x[k] + sp, W) - std::max(p.x[k] - sp, 0.0)) *
                     (std::min(p.y[k] + sp, H) - std::max(p.y[k] - sp, 0.0));
    rows[j].first += w * syy[nb + k];
    rows[j].second += w;
  }
  for (int j = 2; j <= 18; ++j)
    EXPECT_NEAR(rows[j].first / rows[j].second, traction, 1e-9 * std::abs(traction)) << j;
  // The comparison's own file (compare/ writes it with the windows it compares) holds the
  // same bits (the particles' cells: the bonds' are NaN, which equals nothing).
  auto particles = [&](const std::string& file, const char* name) {
    const auto v = appended<double>(file, name);
    return std::vector<double>(v.begin() + std::min<long>(nb, v.size()), v.end());
  };
  compare::CompareOptions co;
  co.out_dir = (dir / "compare").string();
  fs::create_directories(co.out_dir);
  co.run_fem = false;
  compare::compare_case(s, 0.85, co);
  const std::string g = slurp(fs::path(co.out_dir) / "dem_axial_mesh1.vtp");
  EXPECT_EQ(particles(g, "sigma_yy_Pa"), particles(f, "sigma_yy_Pa"));
  EXPECT_EQ(particles(g, "sigma_xx_eq10_Pa"), particles(f, "sigma_xx_eq10_Pa"));
  EXPECT_EQ(particles(g, "sigma_xx_eq10_Pa").size(), static_cast<size_t>(p.size()));
}

// The supports block (write_supports_vtp): a marker per held particle, a load marker per load
// share, a line per bearing plate; and statics: the reactions sum to minus the applied load,
// which the scene states (to 1e-9 of it: the solve's residual is below 1e-12).
TEST(Vtk, SupportsBlockMarkersAndStatics) {
  const fs::path dir = fresh_dir("bbm_vtk_supports_");
  struct Case {
    const char* scene;
    std::vector<std::string> sets;
    int held, plates;  // markers: held particles (from the geometry), bearing plates
    bool anchors;      // the odd rows' end discs anchored to the wall (dem/model.h, Anchor)
  };
  // The column: its bottom row of 11 discs (1 m / 0.1 m, centres on the outline) fixed. The beams: their bearings'
  // particles; the hexagonal cantilever's clamped edge with its wall anchors.
  const Case cases[] = {{"axial_mesh1", {}, 11, 0, false},
                        {"simply_supported", {}, -1, 2, false},
                        {"cantilever", {"dem.packing=hexagonal"}, -1, 0, true}};
  for (const Case& c : cases) {
    std::vector<Override> o;
    for (const std::string& k : c.sets) o.push_back(parse_override(k));
    Scene s = load_scene(std::string(BBM_SOURCE_DIR "/cases/") + c.scene + ".toml", o);
    s.dem.wall_anchors = c.anchors;
    const DemRun run = run_dem(s, s.dem.lambda(), DemRunOptions{});
    ASSERT_EQ(run.model.anchors.empty(), !c.anchors) << c.scene;
    const std::string path = (dir / (std::string(c.scene) + ".vtp")).string();
    write_supports_vtp(path, s, run.model, run.result);
    const std::string f = slurp(path);
    const auto marker = appended<int32_t>(f, "marker");
    const auto R = appended<double>(f, "reaction_N"), L = appended<double>(f, "load_N");
    long supports = 0, loads = 0, plates = 0, anchors = 0;
    for (int32_t m : marker) {
      supports += m == 0;
      loads += m == 1;
      plates += m == 2;
      anchors += m == 3;
    }
    EXPECT_EQ(anchors, static_cast<long>(run.model.anchors.size())) << c.scene;
    if (c.held >= 0) EXPECT_EQ(supports, c.held) << c.scene;
    EXPECT_EQ(loads, static_cast<long>(run.model.loads.size())) << c.scene;
    EXPECT_EQ(plates, c.plates) << c.scene;
    double rx = 0, ry = 0, lx = 0, ly = 0;
    for (size_t q = 0; q < R.size() / 3; ++q) {
      rx += R[3 * q];
      ry += R[3 * q + 1];
      lx += L[3 * q];
      ly += L[3 * q + 1];
    }
    const Vec2 total = s.total_load();
    const double scale = std::hypot(total.x, total.y);
    EXPECT_NEAR(lx, total.x, 1e-9 * scale) << c.scene;
    EXPECT_NEAR(ly, total.y, 1e-9 * scale) << c.scene;
    EXPECT_NEAR(rx, -total.x, 1e-9 * scale) << c.scene;
    EXPECT_NEAR(ry, -total.y, 1e-9 * scale) << c.scene;
  }
}

// Frames from the state at rest (t = 0) to the last step the run took, whatever frame_every.
TEST(Vtk, ExplicitRunWritesFramesAndCollection) {
  const fs::path dir = fresh_dir("bbm_vtk_explicit_");
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/axial_mesh2.toml",
                             {parse_override("dem.solver=explicit"),
                              parse_override("dem.lambda=0.7")});
  DemRunOptions o;
  o.vtk_dir = dir.string();
  o.frame_every = 400;
  const DemRun run = run_dem(s, 0.7, o);
  const long steps = run.explicit_details->stats.steps;
  ASSERT_NE(steps % 400, 0) << "the test wants a last step between two frames";
  const long frames = 1 + steps / 400 + 1;  // t = 0, every 400 steps, the last step
  ASSERT_EQ(static_cast<long>(run.files.size()), frames + 2);  // frames, .pvd, final .vtp
  const std::string text = slurp(dir / "dem_axial_mesh2.pvd");
  size_t count = 0;
  for (size_t at = text.find("<DataSet"); at != std::string::npos;
       at = text.find("<DataSet", at + 1))
    ++count;
  EXPECT_EQ(static_cast<long>(count), frames);
  EXPECT_NE(text.find("timestep=\"0\" group=\"\" part=\"0\" file=\"dem_axial_mesh2_00000000.vtp\""),
            std::string::npos)
      << text;
  char last[64];
  std::snprintf(last, sizeof last, "dem_axial_mesh2_%08ld.vtp", steps);
  EXPECT_NE(text.find(last), std::string::npos) << text;
  // The state at rest is at rest; the last frame is the final state.
  const auto d0 = appended<double>(slurp(dir / "dem_axial_mesh2_00000000.vtp"), "displacement_m");
  ASSERT_FALSE(d0.empty());
  for (double v : d0) ASSERT_EQ(v, 0.0);
  EXPECT_EQ(appended<double>(slurp(dir / last), "displacement_m"),
            appended<double>(slurp(dir / "dem_axial_mesh2.vtp"), "displacement_m"));
}

// The budget's estimate of the steps against the run: the heavy-ball rate predicts the count
// within a factor of two (the measured/optimal ratio of the shipped explicit runs is 1.2).
TEST(Vtk, FrameEstimateIsNearTheSteps) {
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/axial_mesh2.toml",
                             {parse_override("dem.solver=explicit")});
  const FrameEstimate e = estimate_frames(s, s.dem.lambda(), 100);
  const DemRun run = run_dem(s, s.dem.lambda(), DemRunOptions{});
  const double steps = run.explicit_details->stats.steps;
  EXPECT_GT(e.steps, 0.5 * steps);
  EXPECT_LT(e.steps, 2.0 * steps);
  EXPECT_DOUBLE_EQ(e.frames, std::floor(e.steps / 100) + 2);
}

#include "compare/report/report.h"

// The FEM field: the same array names as the DEM, with units, in the same coordinates.
TEST(Vtk, FemFieldReadsBack) {
  const fs::path dir = fresh_dir("bbm_vtk_fem_");
  Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  s.fem.refinements = 2;
  s.fem.refinements_given = true;
  s.fem.degree = 2;  // the scene ships Q3; the patch count below is Q2's
  const fem::Study st = compare::run_fem_study(s, (dir / "fem.vtu").string());
  ASSERT_EQ(st.files.size(), 1u);
  const std::string f = slurp(dir / "fem.vtu");
  EXPECT_EQ(attribute(f, "NumberOfCells"), st.finest.cells * 4);  // a Q2 cell is 2 x 2 patches
  for (const char* a : {"displacement_m", "sigma_xx_Pa", "sigma_yy_Pa", "tau_xy_Pa",
                        "von_mises_Pa"})
    EXPECT_NE(f.find(std::string("Name=\"") + a + "\""), std::string::npos) << a;
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

// A non-finite value never reaches a VTK file: the writer refuses (SolverError, naming the
// file) and leaves neither the file nor its temporary behind. Poisoned by hand: a solver that
// produced a NaN would have stopped earlier, so this is the last line of defence.
TEST(Vtk, NonFiniteValuesAreNeverWritten) {
  const fs::path dir = fresh_dir("bbm_vtk_nan_");
  const Scene s = load_scene(BBM_SOURCE_DIR "/cases/fixed_beam.toml");
  const DemRun run = run_dem(s, 0.715, DemRunOptions{});
  const std::string path = (dir / "poisoned.vtp").string();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    Result r = run.result;
    r.u[3 * (r.particles / 2) + 1] = bad;
    EXPECT_THROW(write_vtp(path, run.model, r, Eigen::VectorXd::Zero(r.u.size())), SolverError);
    Result q = run.result;
    q.bonds.N[3] = bad;
    EXPECT_THROW(write_vtp(path, run.model, q, Eigen::VectorXd::Zero(q.u.size())), SolverError);
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

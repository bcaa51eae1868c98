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
#include <regex>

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
  EXPECT_EQ(attribute(f, "NumberOfPoints"), n);
  EXPECT_EQ(attribute(f, "NumberOfVerts"), n);  // a vertex cell per particle
  EXPECT_EQ(attribute(f, "NumberOfLines"), nb);
  for (const char* a : {"radius_m", "displacement_m", "rotation_rad", "velocity_m_s",
                        "sigma_xx_Pa", "sigma_yy_Pa", "tau_xy_Pa", "von_mises_Pa", "cell_kind",
                        "normal_force_N", "shear_force_N", "moment_Nm", "bond_sigma_max_Pa",
                        "bond_sigma_min_Pa", "bond_tau_Pa", "broken"})
    EXPECT_NE(f.find(std::string("Name=\"") + a + "\""), std::string::npos) << a;
  // Values survive exactly (raw binary): point data per point, cell data per cell (vertex
  // cells first, then the bonds).
  const auto disp = appended<double>(f, "displacement_m");
  ASSERT_EQ(disp.size(), 3u * n);
  const int k = n / 2;
  EXPECT_EQ(disp[3 * k + 1], run.result.u[3 * k + 1]);
  EXPECT_EQ(appended<double>(f, "radius_m")[k], run.model.particles.r[k]);
  const auto N = appended<double>(f, "normal_force_N");
  ASSERT_EQ(N.size(), static_cast<size_t>(n + nb));
  EXPECT_EQ(N[n + 7], run.result.bonds.N[7]);
  EXPECT_EQ(N[0], 0.0);
  const auto kind = appended<int32_t>(f, "cell_kind");
  EXPECT_EQ(kind[n - 1], 0);
  EXPECT_EQ(kind[n], 1);
  const auto pts = appended<double>(f, "Points");
  EXPECT_EQ(pts[3 * k], run.model.particles.x[k]);
  EXPECT_EQ(pts[3 * k + 2], 0.0);
  const auto lines = appended<int64_t>(f, "connectivity", 1);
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

#include "compare/dem_vtk.h"

#include <filesystem>

#include "dem/vtk_output.h"
#include "dem/windows.h"

namespace bbm::compare {

namespace fs = std::filesystem;

std::string dem_stem(const Scene& s, const dem::DemRunOptions& o) {
  return o.vtk_prefix.empty() ? "dem_" + s.name : o.vtk_prefix;
}

namespace {

// The FEM asked what the DEM's file shows, per particle: the FEM's stress averaged over the
// particle's window (the same window, so the same question: compare/fields.cc), the FEM's
// displacement at the particle's centre (as the compared displacements are asked), and
// DEM - FEM of both.
void fem_arrays(const DemVtkInput& in, std::vector<dem::VtpArray>& out) {
  const dem::Model& m = in.run.model;
  const dem::Particles& p = m.particles;
  const size_t n = p.size();
  const std::vector<int> of = dem::particle_windows(m, in.windows.windows);
  const auto& dw = in.windows.field;
  const auto& fw = in.fem->window;
  const char* names[3] = {"sigma_xx_Pa", "sigma_yy_Pa", "tau_xy_Pa"};
  for (int c = 0; c < 3; ++c) {
    dem::VtpArray f{std::string("fem_") + names[c], 1, std::vector<double>(n, NAN)};
    dem::VtpArray d{std::string("dem_minus_fem_") + names[c], 1, std::vector<double>(n, NAN)};
    for (size_t k = 0; k < n; ++k) {
      const int w = of[k];
      if (w < 0 || static_cast<size_t>(w) >= fw.size()) continue;
      f.values[k] = fw[w][c];
      if (static_cast<size_t>(w) < dw.size()) d.values[k] = dw[w][c] - fw[w][c];
    }
    out.push_back(std::move(f));
    out.push_back(std::move(d));
  }
  if (!in.sampler) return;
  dem::VtpArray fu{"fem_displacement_m", 3, std::vector<double>(3 * n, 0.0)};
  dem::VtpArray du{"dem_minus_fem_displacement_m", 3, std::vector<double>(3 * n, 0.0)};
  for (size_t k = 0; k < n; ++k) {
    const auto u = in.sampler->displacement(p.x[k], p.y[k]);
    for (int c = 0; c < 2; ++c) {
      fu.values[3 * k + c] = u[c];
      du.values[3 * k + c] = in.run.result.u[3 * k + c] - u[c];
    }
  }
  out.push_back(std::move(fu));
  out.push_back(std::move(du));
}

}  // namespace

std::vector<std::string> write_dem_vtk(const DemVtkInput& in, const std::string& dir,
                                       const std::string& stem) {
  const dem::DemRun& run = in.run;
  if (dir.empty() || run.result.stress.xx.empty()) return {};  // nothing finite after a blow-up
  dem::VtpExtras e;
  e.window_stress = in.windows.field;
  if (in.offset) e.offset = {0.0, kDemOffsetHeights * in.scene.geometry.height};
  if (in.fem && in.fem->window.size() == in.windows.windows.size()) {
    fem_arrays(in, e.particle);
    e.notes.emplace_back("fem", "fem_*: the FEM (finest level) asked what the DEM shows: its "
                                "stress averaged over the same window, its displacement at the "
                                "particle's centre; dem_minus_fem_*: DEM - FEM");
  }
  if (in.offset)
    e.notes.emplace_back("placement", "this block is drawn 1.2 x the body's height above its "
                                      "reference coordinates (offset_m), beside the FEM block "
                                      "of the .vtm; subtract offset_m for the body's own");
  const Eigen::VectorXd v =
      run.explicit_details ? run.explicit_details->velocity : Eigen::VectorXd();
  const std::string vtp = (fs::path(dir) / (stem + ".vtp")).string();
  dem::write_vtp(vtp, run.model, run.result, v, e);
  const std::string rest = stem.rfind("dem_", 0) == 0 ? stem.substr(4) : stem;
  const std::string sup = (fs::path(dir) / ("supports_" + rest + ".vtp")).string();
  dem::write_supports_vtp(sup, in.scene, run.model, run.result, e.offset);
  return {vtp, sup};
}

}  // namespace bbm::compare

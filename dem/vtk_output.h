// VTK XML output of DEM states for ParaView, written without the VTK library (dem/vtk_output.cc).
//
// One .vtp per state. Each particle is a polygon cell, a regular kDiscSides-gon inscribed in its
// disc, so ParaView shows discs with no filter (area (n / 2 pi) sin(2 pi / n) pi r^2: 0.989 of
// the disc's for n = 24); above kDiscParticlesUpTo particles a hexagon (0.827), so that a
// million particles do not write 24 corners each. Bonds are line cells between the centres.
// Points: the centres first (point k is particle k, the bonds' ends; no cell of their own),
// then each particle's corners in turn; reference positions, z = 0, plus VtpExtras::offset (a
// comparison's .vtm places the DEM beside the FEM; FieldData offset_m says by how much).
// Cells in VTK's PolyData order: the bonds' lines (cell b is bond b), then the particles'
// polygons (cell bonds + k is particle k). Field names end in their SI unit:
//   point data: displacement_m (a corner moves with its disc: u + theta x (corner - centre))
//   cell data of the particles (NaN on the bonds' cells):
//     radius_m, rotation_rad, velocity_m_s,
//     sigma_xx_Pa, sigma_yy_Pa, tau_xy_Pa, von_mises_Pa: the stress the report compares, the
//       consistent particle stress coarse-grained over the comparison's window that stands
//       for the particle (dem/windows.h; dem/README.md, "Windows");
//     sigma_xx_particle_Pa, ...: the consistent stress of the particle itself (dem/stress.h),
//       which the windows sum;
//     sigma_xx_eq10_Pa, sigma_yy_eq10_Pa, tau_xy_eq10_Pa, von_mises_eq10_Pa: eq. (10) as printed;
//     window_centre (the particle whose window is shown, -1: none), and VtpExtras::particle
//   cell data of the bonds (0 on the particles' cells): cell_kind (0 a particle, 1 a bond),
//     normal_force_N, shear_force_N, moment_Nm (end moment of larger magnitude),
//     bond_sigma_max_Pa, bond_sigma_min_Pa, bond_tau_Pa (eqs. (7)(8)), broken (0/1)
//   field data: stress (what sigma_xx_Pa is), offset_m, and VtpExtras::notes
// Files are written under a temporary name and renamed, so a reader never sees half a file.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "dem/model.h"

namespace bbm::dem {

constexpr int kDiscSides = 24;
constexpr long kDiscParticlesUpTo = 100000;
// The corners of each particle's polygon in a file of `particles` particles.
int disc_sides(long particles);

// One more cell array of the particles: `components` values per particle.
struct VtpArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

struct VtpExtras {
  // The window stress per window of comparison_windows(m) (sigma_xx, sigma_yy, tau_xy), when
  // the caller has it (compare/ has); empty: computed here from Result::consistent.
  std::vector<std::array<double, 3>> window_stress;
  std::vector<VtpArray> particle;
  std::array<double, 2> offset{0.0, 0.0};                  // added to every point [m]
  std::vector<std::pair<std::string, std::string>> notes;  // FieldData strings
};

// `velocity` may be empty (static runs: written as zeros).
void write_vtp(const std::string& path, const Model& m, const Result& r,
               const Eigen::VectorXd& velocity = Eigen::VectorXd(),
               const VtpExtras& extras = VtpExtras());

// The size of such a file [bytes] with `extra_doubles` more values per particle, within its
// 4 KiB head (for the frame budget).
size_t vtp_bytes(long particles, long bonds, long extra_doubles = 0);

// The supports, loads and reactions of a state, a .vtp of their own (dem/vtk_supports.cc):
//   a vertex per held or tied particle at the point its reaction acts (support_point), with
//     reaction_N = K u - f_ext on its held or tied translations (what the support does to the
//     body), holds_u_x / holds_u_y / holds_rotation (0 free, 1 held, 2 tied to a bearing
//     plate) and support_kind (1 fixed, 2 pinned, 3 roller, 4 on a bearing plate, 5 a wall
//     anchor's point, 0 a load);
//   a vertex per wall anchor (dem/model.h, Anchor) at its wall point, reaction_N its force;
//   a vertex per load share (Model::loads) at the point it stands for, load_N its force;
//   a line per bearing plate of the scene (a point bearing: a vertex), support_kind its holds;
//   cell data marker (0 a support, 1 a load, 2 a bearing plate, 3 an anchor), point data
//   particle (-1 for a plate's ends). Statics: the reactions and loads sum to zero.
void write_supports_vtp(const std::string& path, const Scene& s, const Model& m,
                        const Result& r, std::array<double, 2> offset = {0.0, 0.0});

// A ParaView collection: (time, file name relative to the .pvd) per frame.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& frames);

}  // namespace bbm::dem

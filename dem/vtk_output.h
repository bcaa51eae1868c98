// VTK XML output of DEM states for ParaView (VTK CommonDataModel + IOXML only).
//
// One .vtp per state: particles are the points (reference positions, z = 0, so the DEM and the
// FEM .vtu overlay in the same coordinates; warp by `displacement` to see the deformed shape),
// bonds are line cells between them.
//   point data: radius [m] (for the Glyph filter's scale), displacement [m], rotation [rad],
//               velocity [m/s], sigma_xx, sigma_yy, tau_xy, von_mises [Pa] (eq. (10))
//   cell data:  N, V [N], M [N m] (end moment of larger magnitude), sigma_max, sigma_min, tau
//               [Pa] (eqs. (7)(8)), broken (0/1)
// Files are written under a temporary name and renamed, so a reader never sees half a file.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "dem/model.h"

namespace bbm::dem {

// `velocity` may be empty (static runs: written as zeros).
void write_vtp(const std::string& path, const Model& m, const Result& r,
               const Eigen::VectorXd& velocity = Eigen::VectorXd());

// A ParaView collection: (time, file name relative to the .pvd) per frame.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& frames);

}  // namespace bbm::dem

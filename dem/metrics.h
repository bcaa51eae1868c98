// Scalar answers of a DEM run, named as in DESIGN.md (snake case, unit last).
#pragma once

#include <map>
#include <string>

namespace bbm::dem {

struct Model;
struct Result;

// Over all particles, as the paper defines its Table 3 quantities:
//   uy_max_mm     largest |u_y|                     ux_max_mm   largest |u_x|
//   sx_max_mpa    largest particle sigma_xx (eq. 10) sx_min_mpa  smallest particle sigma_xx
//   sy_max_mpa    largest particle sigma_yy          sy_min_mpa  smallest particle sigma_yy
//   txy_abs_mpa   largest |tau_xy| (symmetric part of the eq. (10) tensor)
// and, for columns and beams:
//   uy_top_mean_mm  mean u_y of the top-edge particles (signed; the column's d_y)
//   uy_mid_mm       u_y of the particle nearest the centre of the body (signed)
// Bonds: bond_sigma_max_mpa, bond_sigma_min_mpa, bond_tau_max_mpa (eqs. 7, 8), bonds_broken.
std::map<std::string, double> compute_metrics(const Model& m, const Result& r);

}  // namespace bbm::dem

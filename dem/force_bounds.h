// Error bars on everything the DEM computes from its bond forces (section forces, eqs. (7)(8)
// stresses, eq. (10) and the consistent particle stresses, section resultants), given a bound E
// on the energy norm of the displacement error, ||e||_K = sqrt(e^T K e), e = u - u* (an iterative
// static solve's, dem/static_amg.h; dem/README.md, "Error bars on forces and stresses").
//
// Why a bond force is bounded by the energy norm. K = sum_b P_b^T k_b P_b + the anchors' 3 x 3
// stiffnesses, every term positive semi-definite, so each bond's share of the error's energy is
// at most the whole: e_b^T k_b e_b <= ||e||_K^2. A bond's end force along a unit vector a of its
// six local DOFs is a^T k_b u_b, and Cauchy-Schwarz in k_b's semi-inner product gives
//   |a^T k_b e_b| <= sqrt(a^T k_b a) sqrt(e_b^T k_b e_b) <= sqrt(a^T k_b a) E.
// A linear combination over several bonds, sum_b l_b(e_b) with |l_b(e_b)| <= beta_b ||e_b||_kb,
// is at most sqrt(sum_b beta_b^2) E (Cauchy-Schwarz over the bonds, whose energies add up to at
// most E^2). Where quantities are combined further (a window's average of particle stresses, the
// larger of two end moments, an extreme over the body) the bars add by the triangle inequality
// or take the largest (max and |.| are 1-Lipschitz), so every bar here bounds its error whenever
// E bounds ||e||_K.
#pragma once

#include <vector>

#include "dem/model.h"

namespace bbm::dem {

struct ForceBars {
  double energy_error = 0.0;  // E [J^1/2]
  // Per bond, absolute bars in the units of BondState: N, V, Mi, Mj, sigma_max, sigma_min, tau.
  BondState bonds;
  // Per bond, the bar on each Cartesian component of the force it exerts on either end [N].
  std::vector<double> fx, fy;
  // Per particle and component (xx, xy, yx, yy) [Pa]: eq. (10) as printed, and the consistent
  // stress (bond and anchor forces, the reactions at held translations; the loads are exact).
  ParticleStress stress, consistent;
  // Bonds whose eqs. (7)(8) stress lies within its bar of a strength of the material: the
  // broken count is exact when there are none, else uncertain by at most this many.
  int uncertain_breaks = 0;
};

// Throws MechanismError for a model with ties (their constraint forces are not bond forces).
ForceBars force_bars(const Model& m, const Result& r, double energy_error);

// The bar on the resultants N, V [N] and M [N m] that compare/compare.cc's dem_section sums across
// x = x0 about (x0, yc): the same bonds, each bond's term bounded as above, summed over the bonds
// in quadrature (Cauchy-Schwarz over the bonds).
struct SectionBars {
  double N = 0.0, V = 0.0, M = 0.0;
};
SectionBars section_bars(const Model& m, const ForceBars& bars, double x0, double yc);

}  // namespace bbm::dem

// Particle volumes that tile the body, and a particle stress that uses every force on the
// particle: the consistent stress beside eq. (10) as printed (dem/README.md, "Stress").
//
// Eq. (10) as printed, sigma_p = (1/(pi r^2 b)) sum_c F_c (x) s_c over the bonds only, is kept
// (Result::stress) and named as such in the reports. It is not the continuum's stress: the disc
// volumes do not tile the body, and a loaded or supported particle leaves out its load or its
// reaction. The consistent stress (Result::consistent) is
//
//     V_p sigma_p = sum_{forces f on p} (x_f - x_p) (x) F_f
//
// over the bond forces (at the contact points of eq. (10)), the external loads (at the boundary
// point each represents: the centroid of its tributary segment) and the support reactions (at
// the particle's point on the supported edge), with V_p = b |T_p| the area of the particle's
// tile T_p times the thickness. The tiles are the power (Laguerre) cells of the discs, weights
// r^2, clipped to the body: they tile the body exactly, and each face passes through the
// radical point of two discs, which for touching discs is their contact point. In static
// equilibrium (sum_f F_f = 0 on every particle) and because a bond pushes its two particles
// with opposite forces at the same contact point,
//
//     sum_p V_p sigma_p = sum_{external f} x_f (x) F_f = integral of the continuum stress
//
// when the continuum carries the same tractions (the stress-volume identity, derived in
// dem/README.md and tested to round-off).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "cases/scene.h"

namespace bbm::dem {

struct Particles;
struct Model;
struct ParticleStress;

using Polygon = std::vector<std::array<double, 2>>;  // counter-clockwise vertices

struct Tiles {
  std::vector<Polygon> cell;  // per particle: its power cell clipped to the body
  std::vector<double> area;   // |T_p| [m^2]
  // Per particle: the cell's bounding box {x_min, x_max, y_min, y_max} (window_stress's quick
  // inside / outside test); empty cells have an empty box (+inf, -inf, +inf, -inf).
  std::vector<std::array<double, 4>> box;
};

// Power cells of the particles (weights r^2) clipped to [0, W] x [0, H]; none (empty Tiles)
// when a particle lies outside that rectangle or it has no area. Throws SolverError
// if the cells do not add up to the body (to 1e-9): a packing sparser than the neighbour
// search (5 r_max), or two coincident particles.
Tiles power_tiles(const Particles& p, const Geometry& body);

// Area of a polygon, and of its part inside the box [x0, x1] x [y0, y1].
double polygon_area(const Polygon& poly);
double area_in_box(const Polygon& poly, double x0, double x1, double y0, double y1);

// The consistent stress of displacement u (full tensor, sigma_ab = (1/V_p) sum arm_a F_b),
// given the bond part sum_c (x_c - x_p)_a (F_c)_b (eq. (10)'s numerator, not yet divided by a
// volume): adds the loads (Model::loads, at their points) and the reactions K u - f_ext on the
// held translations (at the particle's point on its supported edge), divides by b |T_p|.
ParticleStress consistent_stress(const Model& m, const Eigen::VectorXd& u,
                                 const ParticleStress& bond_part);

// Coarse-graining windows (dem/README.md, "Windows"): one box a x c per particle of the
// largest radius, centred on it, clipped to the body. compare/ uses two primitive cells each
// way (primitive_cell: square packings spacing x spacing, hexagonal spacing x row pitch): a
// union of whole cells, on which under a uniform strain the DEM sum
// sum_p |T_p cap box| sigma_p is the lattice's homogenised stress times |box| whatever the
// split of a cell between its kinds of disc; clipped at an edge or a corner it is still one.
struct Window {
  int centre = 0;                      // the particle it is centred on
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // the box, clipped to the body
  double area() const { return (x1 - x0) * (y1 - y0); }
};
std::vector<Window> coarse_windows(const Model& m, double a, double c);
// The primitive cell a x c of the model's packing: a = the spacing of the largest discs along
// a row, c = the pitch of their rows.
std::array<double, 2> primitive_cell(const Model& m);

// The window stress sigma_W = sum_p |T_p cap W| sigma_p / |W| of a particle stress field, as
// (sigma_xx, sigma_yy, tau_xy = (sigma_xy + sigma_yx) / 2).
std::vector<std::array<double, 3>> window_stress(const Model& m, const ParticleStress& s,
                                                 const std::vector<Window>& w);

// Where the reaction of a held particle acts: its centre projected on the first edge with an
// edge support it is on (left, right, bottom, top), else on the first edge it is on (a
// bearing's); the centre when it is on none.
std::array<double, 2> support_point(const Model& m, int k);

}  // namespace bbm::dem

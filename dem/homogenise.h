// The bonded-disc lattice as a continuum: its homogenised plane-stress constants (Cauchy-Born
// with the particle rotations as internal variables, derived in dem/README.md, "Homogenisation"),
// the discrete section of a strip of N rows (the edge rows' share of area and second moment),
// and the two-parameter match (lambda, E_bond) of the lattice's constants to the material's.
#pragma once

#include <string>

#include "cases/scene.h"

namespace bbm::dem {

// Plane-stress stiffness per unit thickness [Pa] in Voigt form with engineering shear:
// (sigma_xx, sigma_yy, tau_xy) = C (eps_xx, eps_yy, gamma_xy); orthotropic in the packings' axes
// (C16 = C26 = 0 by the mirror symmetry of every packing).
struct LatticeConstants {
  double C11 = 0, C22 = 0, C12 = 0, C66 = 0;
  double Ex() const { return C11 - C12 * C12 / C22; }  // uniaxial stress along x
  double Ey() const { return C22 - C12 * C12 / C11; }
  double nu_xy() const { return C12 / C22; }           // -eps_yy / eps_xx under sigma_xx
  double G() const { return C66; }
};

// Constants of the infinite lattice of `kind` with bond height coefficient lambda and bond
// modulus E_b. `row_pitch` (hexagonal only; 0: the ideal sqrt(3) a / 2) is the distance between
// rows in units of the spacing a: a stretched lattice is orthotropic. Closed forms for the
// ideal lattices (dem/README.md): square C11 = C22 = E_b lambda, C12 = 0, C66 = E_b lambda^3/2;
// square_centered (kappa = s / sqrt 2, rho_d = 2 s^2 lambda^2) C11 = E_b lambda (1 + kappa
// (1 + rho_d)), C12 = E_b lambda kappa (1 - rho_d), C66 = E_b lambda (lambda^2 / 2 + kappa);
// hexagonal E = 2 sqrt 3 lambda E_b (1 + rho) / (3 + rho), nu = (1 - rho) / (3 + rho),
// G = (sqrt 3 / 4) lambda E_b (1 + rho), rho = lambda^2. Computed here from the bond star of one
// cell, so the stretched hexagonal lattice is covered too (its rotation relaxes: the Bravais
// correction).
LatticeConstants lattice_constants(Packing kind, double lambda, double bond_young,
                                   double small_radius = 0.4, double row_pitch = 0.0);

// The lattice constants the scene's packing has (its actual hexagonal row pitch).
LatticeConstants scene_lattice(const Scene& s, double lambda, double bond_young);

// The two parameters of the "lattice" calibration: E_b and lambda such that the lattice's
// constants match the material's. The hexagonal lattice can match E_x and nu_xy (nu in
// (-1, 1/3]); the square packings cannot reach nu = 0.25 (square: nu = 0; square_centered:
// nu <= s/(sqrt 2 + s) = 0.22), so for them E_x and G = E / (2 (1 + nu)) are matched and their
// nu is what it is. `matched` names the pair. A plane-strain scene (fem.plane = "strain") is
// matched to its plane's moduli E' = E / (1 - nu^2), nu' = nu / (1 - nu); InputError on
// dem.calibration when the packing cannot reach them (hexagonal: nu' outside (-3/7, 1/3)).
struct LatticeMatch {
  double lambda = 0, bond_young = 0;
  std::string matched;   // "E_x and nu_xy" or "E_x and G"
  std::string plane;     // empty in plane stress; in plane strain, the moduli E', nu' matched
  LatticeConstants lattice;
};
LatticeMatch match_lattice(const Scene& s);

// The discrete section of a strip of the packing with `rows` row gaps across its depth
// (periodic along its axis, every particle's translations and rotation relaxed), against the
// homogenised continuum strip of the same depth (between the outermost centres): f_A = EA_N /
// (E_x H), f_I = EI_N / (E_x H^3 / 12). The row bonds on the two edges have `edge` times their
// section, those of the rows next to them `next` times (1 and 1: the packing as built).
struct StripFactors {
  double f_A = 0, f_I = 0;
};
StripFactors strip_factors(Packing kind, double lambda, int rows, double small_radius,
                           double row_pitch, double edge, double next);

// The section-matching correction: edge row bonds at (1/2 - delta), the next rows' at
// (1 + delta) make the strip's discrete area and second moment the continuum's (f_A = f_I = 1
// to 1e-10): an end correction of the section's quadrature (dem/README.md, "Section"). For the
// square packing delta = (2 + lambda^2) N / (24 (N - 1)) in closed form.
double section_delta(Packing kind, double lambda, int rows, double small_radius,
                     double row_pitch);

}  // namespace bbm::dem

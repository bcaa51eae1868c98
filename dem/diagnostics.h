// Where the DEM is out of its depth: conditions under which its answers are not to be trusted
// as a model of the continuum, said in one line each (not failures; dem/README.md, "Warnings").
#pragma once

#include <string>
#include <vector>

#include "cases/scene.h"

namespace bbm::dem {

struct Model;
struct ExplicitRun;

// Row count of the largest discs across the shorter side of the body.
int rows_across_shorter_side(const Model& m);

// One line per condition: fewer than 6 particle rows across the shorter side; a bond as deep as
// it is long or deeper (h >= l, where Euler-Bernoulli bonds stop being beams: lambda >= 1 for
// equal discs); lambda below the range the paper calibrates (0.5); hexagonal rows whose fitted
// pitch is more than 2 % off sqrt(3) r; particle centres that do not span the body.
std::vector<std::string> warnings(const Scene& s, const Model& m, double lambda);

// fem.plane = "strain" under a policy that calibrates on E alone (paper, column) where the
// plane changes the continuum's bending stiffness by more than 1 %: the factor 1 / (1 - nu^2);
// in plane stress under those policies, a material.poisson whose shear stiffness moves the
// continuum's deflection more than 1 % from the paper's nu = 0.25 (Timoshenko's shear share);
// under lattice and section, a square packing where the plane's nu' = nu / (1 - nu) exceeds 1/2
// (it matches E' and G, not nu': the measured deflection error).
std::vector<std::string> plane_warnings(const Scene& s);

// An explicit run's failure modes that `bbm study --failure stability` charts (dem/README.md,
// "Where the methods fail"): mass damping more than 3 times off the heavy-ball optimum (or none),
// and a converged run that took more than 3 times the steps N_opt the spectrum allows.
std::vector<std::string> explicit_warnings(const ExplicitRun& r);

}  // namespace bbm::dem

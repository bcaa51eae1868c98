// The FEM's failure modes said at run time, by every comparison (compare/compare.cc): Q1 in
// bending and low-order elements in near-incompressible plane strain. The studies that chart
// these modes are in compare/studies/ (`bbm study --failure locking`).
#pragma once

#include <string>
#include <vector>

#include "cases/scene.h"

namespace bbm::compare::failure {

// Q1 one cell deep in pure bending (derivation in dem/README.md, "Where the methods fail"): the
// ratio of its deflection to the exact one for cells of length/depth `aspect`,
//   1 / (1 / (1 - nu'^2) + aspect^2 / (2 (1 + nu'))),
// nu' = nu in plane stress, nu / (1 - nu) in plane strain (which makes it vanish as nu -> 1/2:
// volumetric locking on top of shear locking).
double q1_locking_ratio(double aspect, double nu, bool plane_strain);

// A load across the body's longer axis (a beam in bending, not a column).
bool in_bending(const Scene& s);
// The FEM's failure modes said at run time (`bbm run`, in the report and on stderr): Q1 in
// bending (shear locking, with its closed-form ratio), low-order elements in near-incompressible
// plane strain (volumetric locking).
std::vector<std::string> fem_warnings(const Scene& s);

}  // namespace bbm::compare::failure

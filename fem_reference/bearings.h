// Bearings ([[supports.bearing]]) in the FEM as constraint lines, from plain data (no deal.II):
// plane_elasticity_assembly.cc lists the boundary DOFs of the edges that carry a bearing, this
// turns them into lines u_slave = sum_m c_m u_m (an empty sum holds the DOF at zero).
//  - a point: the DOFs at the vertex there (the mesh has one, cases/supports.h) of the held
//    components;
//  - a fixed plate: both components of every DOF on the stretch;
//  - a pinned plate, or one that rolls along its edge: a rigid plate hinged at its centre,
//    u_normal(t) = theta (t - t_c), every normal DOF tied to the one farthest from the centre
//    (theta is free, so the reactions have no moment about the centre); along the edge pinned
//    holds every DOF, a roller ties them to one.
// DOFs already constrained (hanging nodes, edge supports) are left as they are.
#pragma once

#include <utility>
#include <vector>

#include "cases/scene.h"

namespace bbm::fem {

struct BoundaryDof {
  long dof = 0;
  int component = 0;  // 0: u_x, 1: u_y
  double x = 0, y = 0;
  bool constrained = false;
};

struct ConstraintLine {
  long slave = 0;
  std::vector<std::pair<long, double>> entries;  // (master, coefficient)
};

// Lines for every bearing of the scene. `dofs` may hold duplicates (a DOF seen from two faces
// or two ranks); the result is the same on every rank given the same list.
std::vector<ConstraintLine> bearing_constraints(const Scene& s, std::vector<BoundaryDof> dofs);

}  // namespace bbm::fem

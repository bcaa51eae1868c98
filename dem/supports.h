// Bearings (points and plates) and patch loads in the DEM: which particles a support or a load
// acts on, and what it holds there (cases/README.md, "What each support holds").
#pragma once

#include <vector>

#include "cases/scene.h"
#include "dem/packing.h"

namespace bbm::dem {

struct Model;
struct PointLoad;

// The particles of `b`'s edge whose centres lie on the bearing's stretch (within 1e-9 of the
// edge length), sorted along the edge; for a point, or a plate narrower than the particle
// spacing that covers no centre, the edge particle nearest to its centre.
std::vector<int> bearing_particles(const Particles& p, const Scene& s, const Bearing& b);

// Hold and tie the DOFs of every bearing of the scene (Model::held, Model::ties):
//  - a point, or a plate on one particle: that particle holds what a pinned / roller / fixed
//    particle holds on an edge support;
//  - a fixed plate: every particle on it holds u_x, u_y and its rotation;
//  - a pinned plate, or one that rolls along its edge: the particles move with a rigid plate
//    hinged at its centre: the displacement normal to the edge is theta (s - s_c), tied to the
//    particle farthest from the centre (theta is free, so the reaction's moment about the
//    centre is zero); along the edge, pinned holds every particle, a roller ties them to one
//    common value; particle rotations are free (each particle is hinged to the plate).
void apply_bearings(Model& m, const Scene& s);

// Adds to f_ext the couple (x_f - x_p) x F of a load share acting at its point on the edge,
// about its particle's centre (supports.cc says why).
void add_load_couple(Model& m, const PointLoad& l);

// Add the patch loads to Model::f_ext: each edge particle gets the load over the overlap of its
// tributary length (as for an edge load) with the patch, so the forces add up to the patch's
// total and, when the patch ends fall on tributary boundaries, have its centroid.
void apply_patches(Model& m, const Scene& s);

// Tributary stretch [a_k, b_k] of each particle at sorted coordinates t along an edge [0, L].
std::vector<std::pair<double, double>> tributary_stretches(const std::vector<double>& t, double L);

}  // namespace bbm::dem

// Section cuts of the DEM body and their resultants (dem/README.md, "Section resultants").
//
// The rule. A cut asked at x = x_c is a free body: the particles on one side, with their loads
// and reactions. Every bond then crosses the cut (its two particles on different sides) or does
// not; so does every wall anchor (its wall point is on the support's side). A particle whose
// centre lies on the line x = x_c (within 1e-3 of its radius: the hexagonal packing's odd rows
// at a cut between two even-row particles) would make the free body ambiguous, so the line that
// splits the particles is moved off it, halfway to the next column of centres towards the
// middle of the body: the particles on the cut go with the nearer end of the body, where its
// supports are. The resultants are those the right part exerts on the left across the split,
// taken about (x_c, y_c): N, V [N] and M [N m], counter-clockwise (sagging) positive. In static
// equilibrium they are minus the left part's external forces (loads, reactions, the anchors'
// wall forces) and plus the right part's, both about (x_c, y_c): where one side carries no
// support they equal the scene's statics exactly (its loads act at their points on the edge,
// dem/model.cc, so the model's load is statically the scene's).
#pragma once

#include "dem/model.h"

namespace bbm::dem {

struct SectionCut {
  double x = 0.0, yc = 0.0;  // the moment's point (x_c, y_c)
  double split = 0.0;        // particles with x < split are the left part
  // Where the other choice of side for the particles on the cut would put the split (equal to
  // `split` when no centre lies on the cut): the resultant's dependence on the free body.
  double other_split = 0.0;
  bool through_centres() const { return split != other_split; }
};

SectionCut section_cut(const Model& m, double x, double yc);

struct SectionForces {
  double N = 0.0, V = 0.0, M = 0.0;
};

// The bonds and anchors that cross the split, summed about (x_c, y_c).
SectionForces section_forces(const Model& m, const Eigen::VectorXd& u, const BondState& bonds,
                             const SectionCut& c);

// The same sum with the particles on the cut given to the other side: the resultant of the
// other free body the cut could have meant. |this - section_forces| is the definition's
// ambiguity (zero when those particles carry no load, reaction or anchor).
SectionForces other_side_forces(const Model& m, const Eigen::VectorXd& u,
                                const BondState& bonds, const SectionCut& c);

}  // namespace bbm::dem

#include "dem/section.h"

#include <algorithm>
#include <cmath>

namespace bbm::dem {

SectionCut section_cut(const Model& m, double x, double yc) {
  const Particles& p = m.particles;
  SectionCut c;
  c.x = x;
  c.yc = yc;
  c.split = c.other_split = x;
  // The next column of centres on either side of the cut, and whether a centre lies on it.
  double below = -INFINITY, above = INFINITY, rmin = INFINITY;
  bool on = false;
  for (int k = 0; k < p.size(); ++k) {
    rmin = std::min(rmin, p.r[k]);
    const double d = p.x[k] - x;
    if (std::abs(d) <= 1e-3 * p.r[k]) {
      on = true;
    } else if (d < 0) {
      below = std::max(below, p.x[k]);
    } else {
      above = std::min(above, p.x[k]);
    }
  }
  if (!on) return c;
  const double right = std::isfinite(above) ? 0.5 * (x + above) : x + rmin;
  const double left = std::isfinite(below) ? 0.5 * (x + below) : x - rmin;
  // The particles on the cut go with the nearer end of the body: the split moves towards the
  // middle (the left half's cut puts them on the left, so the split passes right of them).
  const bool left_half = x < 0.5 * m.body.width;
  c.split = left_half ? right : left;
  c.other_split = left_half ? left : right;
  return c;
}

namespace {

SectionForces forces_at(const Model& m, const Eigen::VectorXd& u, const BondState& bonds,
                        double split, double x0, double yc) {
  SectionForces out;
  const Bonds& B = m.bonds;
  const Particles& p = m.particles;
  // A force (fx, fy) and couple mz the right part exerts on the left, at (px, py).
  auto add = [&](double fx, double fy, double mz, double px, double py) {
    out.N += fx;
    out.V += fy;
    out.M += mz + (px - x0) * fy - (py - yc) * fx;
  };
  for (int b = 0; b < B.size(); ++b) {
    const int i = B.i[b], j = B.j[b];
    const bool i_left = p.x[i] < split, j_left = p.x[j] < split;
    if (i_left == j_left) continue;
    const double c = B.c[b], s = B.s[b];
    // Local end forces the nodes exert on the bond (model_solve.cc): node i (-N, V, Mi), node j
    // (N, -V, Mj). The bond acts on its particle with the opposite.
    const int left = i_left ? i : j;
    const double fl0 = i_left ? -bonds.N[b] : bonds.N[b];
    const double fl1 = i_left ? bonds.V[b] : -bonds.V[b];
    const double ml = i_left ? bonds.Mi[b] : bonds.Mj[b];
    add(-(c * fl0 - s * fl1), -(s * fl0 + c * fl1), -ml, p.x[left], p.y[left]);
  }
  // A wall anchor crosses the split when its particle and its wall point lie on different sides.
  // F = -K_a u_k is its force and couple on the particle at the centre; the wall end carries the
  // opposite resultant (the condensed element is in equilibrium), so either end gives the same
  // sum about (x0, yc).
  for (const Anchor& a : m.anchors) {
    const int k = a.particle;
    const bool particle_left = p.x[k] < split, wall_left = a.x < split;
    if (particle_left == wall_left) continue;
    const Eigen::Vector3d F = -(a.K * u.segment<3>(3 * k));
    const double sign = particle_left ? 1.0 : -1.0;  // on the left particle, or the left wall
    add(sign * F[0], sign * F[1], sign * F[2], p.x[k], p.y[k]);
  }
  return out;
}

}  // namespace

SectionForces section_forces(const Model& m, const Eigen::VectorXd& u, const BondState& bonds,
                             const SectionCut& c) {
  return forces_at(m, u, bonds, c.split, c.x, c.yc);
}

SectionForces other_side_forces(const Model& m, const Eigen::VectorXd& u,
                                const BondState& bonds, const SectionCut& c) {
  return forces_at(m, u, bonds, c.other_split, c.x, c.yc);
}

}  // namespace bbm::dem

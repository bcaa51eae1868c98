// The beam bond: a 2-node Euler-Bernoulli frame element between two disc centres
// (paper section 2.2, eq. (6)), with h = 2 lambda min(r1, r2), A = b h, I = b h^3 / 12.
//
// Local DOFs are [u1, v1, th1, u2, v2, th2]: u along the bond (from particle 1 to particle 2),
// v across it, th counter-clockwise. In that convention the element stiffness is
//
//        | EA/l    0        0       -EA/l    0        0      |
//        |  0    12EI/l^3  6EI/l^2    0   -12EI/l^3  6EI/l^2  |
//   K =  |  0    6EI/l^2   4EI/l      0   -6EI/l^2   2EI/l    |
//        | -EA/l   0        0        EA/l    0        0      |
//        |  0   -12EI/l^3 -6EI/l^2    0    12EI/l^3 -6EI/l^2  |
//        |  0    6EI/l^2   2EI/l      0   -6EI/l^2   4EI/l    |
//
// What we found in the printed eq. (6): its 6EI/l^2 terms carry the signs of a clockwise
// rotation convention (fine on its own), but K(3,6) = K(6,3) = -2EI/l is wrong in either
// convention. With it a rigid rotation (v2 - v1 = l th, th1 = th2 = th) gives end moments
// 4EI th / l instead of zero, so the printed matrix is not a valid stiffness. We implement the
// matrix above, and keep the printed one (`beam_stiffness_printed_eq6`) only so a test can show
// the defect. Derivation: cubic Hermite interpolation of v with v(0)=v1, v'(0)=th1, v(l)=v2,
// v'(l)=th2, and K_ab = integral EI N_a'' N_b'' dx (bending) plus EA/l (bar).
#pragma once

#include <Eigen/Dense>

namespace bbm::dem {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct BeamSection {
  double A = 0.0, I = 0.0, h = 0.0;
};

// Eq. (6) row: h = 2 lambda min(r1, r2), A = b h, I = b h^3 / 12.
inline BeamSection beam_section(double r1, double r2, double lambda, double thickness) {
  BeamSection s;
  s.h = 2.0 * lambda * std::min(r1, r2);
  s.A = thickness * s.h;
  s.I = thickness * s.h * s.h * s.h / 12.0;
  return s;
}

// Local stiffness (counter-clockwise rotations), as derived above.
inline Mat6 beam_stiffness_local(double E, double A, double I, double l) {
  const double a = E * A / l, c12 = 12 * E * I / (l * l * l), c6 = 6 * E * I / (l * l),
               c4 = 4 * E * I / l, c2 = 2 * E * I / l;
  Mat6 K;
  K << a, 0, 0, -a, 0, 0,          //
      0, c12, c6, 0, -c12, c6,     //
      0, c6, c4, 0, -c6, c2,       //
      -a, 0, 0, a, 0, 0,           //
      0, -c12, -c6, 0, c12, -c6,   //
      0, c6, c2, 0, -c6, c4;
  return K;
}

// Eq. (6) exactly as printed (clockwise rotations, K(3,6) = -2EI/l). Not used by the solver.
inline Mat6 beam_stiffness_printed_eq6(double E, double A, double I, double l) {
  const double a = E * A / l, c12 = 12 * E * I / (l * l * l), c6 = 6 * E * I / (l * l),
               c4 = 4 * E * I / l, c2 = 2 * E * I / l;
  Mat6 K;
  K << a, 0, 0, -a, 0, 0,          //
      0, c12, -c6, 0, -c12, -c6,   //
      0, -c6, c4, 0, c6, -c2,      //
      -a, 0, 0, a, 0, 0,           //
      0, -c12, c6, 0, c12, c6,     //
      0, -c6, -c2, 0, c6, c4;
  return K;
}

// Global <- local rotation for a bond at angle phi (cos c, sin s): u_local = T u_global.
inline Mat6 beam_rotation(double c, double s) {
  Mat6 T = Mat6::Zero();
  for (int n = 0; n < 2; ++n) {
    T(3 * n, 3 * n) = c;
    T(3 * n, 3 * n + 1) = s;
    T(3 * n + 1, 3 * n) = -s;
    T(3 * n + 1, 3 * n + 1) = c;
    T(3 * n + 2, 3 * n + 2) = 1.0;
  }
  return T;
}

// Global element stiffness T^T K T for a bond from (x1, y1) to (x2, y2).
inline Mat6 beam_stiffness_global(double E, const BeamSection& s, double x1, double y1,
                                  double x2, double y2) {
  const double dx = x2 - x1, dy = y2 - y1, l = std::hypot(dx, dy);
  const Mat6 T = beam_rotation(dx / l, dy / l);
  return T.transpose() * beam_stiffness_local(E, s.A, s.I, l) * T;
}

}  // namespace bbm::dem

// Corner singularities of plane elasticity on the scene's rectangle (no deal.II here).
//
// The Williams exponent of a clamped-free wedge, derived with the Kolosov-Muskhelishvili
// potentials. Near the corner take phi(z) = A z^lambda, psi(z) = B z^lambda (A, B complex,
// lambda real). Displacement and the resultant force along an arc from a fixed point are
//   2 mu (u_x + i u_y) = kappa phi - z conj(phi') - conj(psi),
//   F                  = phi + z conj(phi') + conj(psi)     (traction-free ray <=> F = 0 on it),
// which on the ray z = r e^(i theta) read
//   2 mu U = r^lambda [kappa A e^(i lambda theta) - lambda conj(A) e^(i (2 - lambda) theta)
//                      - conj(B) e^(-i lambda theta)],
//   F      = r^lambda [A e^(i lambda theta) + lambda conj(A) e^(i (2 - lambda) theta)
//                      + conj(B) e^(-i lambda theta)].
// Clamped face theta = 0 (U = 0): conj(B) = kappa A - lambda conj(A). Free face theta = alpha
// (F = 0), with that conj(B):
//   A (e^(i lambda alpha) + kappa e^(-i lambda alpha)) + conj(A) lambda e^(-i lambda alpha)
//     (e^(2 i alpha) - 1) = 0,
// i.e. A P + conj(A) Q = 0. With its conjugate, conj(A) conj(P) + A conj(Q) = 0, a non-zero A
// needs |P|^2 = |Q|^2:
//   kappa^2 + 1 + 2 kappa cos(2 lambda alpha) = 4 lambda^2 sin^2(alpha).
// Displacements go as r^lambda and stresses as r^(lambda - 1). For alpha = pi / 2 and
// kappa = (3 - nu) / (1 + nu) = 2.2 (plane stress, nu = 0.25) the smallest root is
// lambda = 0.7811: sigma ~ r^-0.219. (A numerical 4 x 4 determinant of the same boundary
// conditions, with the stresses from sigma_xx + sigma_yy = 4 Re phi' and sigma_yy - sigma_xx
// + 2 i sigma_xy = 2 (conj(z) phi'' + psi'), gives the same roots; the next eigenvalues are
// complex with real part 1.72, not singular.) The same steps give the free-free wedge
// sin(lambda alpha) = +- lambda sin(alpha) (a crack, alpha = 2 pi: lambda = 1/2) and the
// clamped-clamped one kappa sin(lambda alpha) = +- lambda sin(alpha), whose 90-degree roots
// are >= 1; a roller (symmetry) face reflects a 90-degree corner into a 180-degree one, whose
// roots are integers. So on a rectangle's corners only clamped-free ones are singular.
//
// Bearing plates ([[supports.bearing]]) add singular points inside an edge: where a plate ends,
// the edge changes from held (the plate's rigid motion) to free on a straight boundary, the
// wedge alpha = pi. There sin(alpha) = 0 and the clamped-free equation reads
//   kappa^2 + 1 + 2 kappa cos(2 pi lambda) = 0,  cos(2 pi lambda) = -(kappa^2 + 1) / (2 kappa),
// below -1 for every kappa > 1: no real root; the roots are lambda = 1/2 + i ln(kappa) / (2 pi)
// (cos(2 pi lambda) = -cosh(ln kappa) there), the bonded rigid punch's oscillating r^(-1/2)
// singularity. A plate that holds only the normal displacement (a roller plate: frictionless)
// gives the smooth punch's r^(-1/2) exactly. Either way Re lambda = 1/2: the convergence orders
// are bounded with lambda = 1/2. A point bearing (width 0) carries its reaction as a point force:
// Flamant's solution, stresses ~ 1/r and displacements ~ ln r, lambda = 0 (the displacement
// next to it does not converge at all).
//
// All of the above is for the isotropic material. With an orthotropic material.stiffness the
// corner exponents are other roots (of the Stroh/Lekhnitskii eigen-problem), not derived here:
// its clamped-free corners and plate ends are listed with lambda = NaN, "unknown", and the
// verdicts say so (convergence.cc, rule 5). A point force keeps lambda = 0: stresses ~ P / r by
// dimensions in any homogeneous linear material.
#include <cmath>

#include "fem_reference/fem.h"

namespace bbm::fem {

double kolosov_kappa(double nu, bool plane_strain) {
  return plane_strain ? 3.0 - 4.0 * nu : (3.0 - nu) / (1.0 + nu);
}

double clamped_free_equation(double lambda, double kappa, double alpha) {
  const double s = std::sin(alpha);
  return kappa * kappa + 1.0 + 2.0 * kappa * std::cos(2.0 * lambda * alpha) -
         4.0 * lambda * lambda * s * s;
}

double williams_clamped_free(double kappa, double alpha) {
  // f(0+) = (kappa + 1)^2 > 0; scan for the first sign change, then bisect to round-off.
  const auto f = [&](double l) { return clamped_free_equation(l, kappa, alpha); };
  const int n = 2000;
  double lo = 1e-9, flo = f(lo);
  for (int k = 1; k <= n; ++k) {
    const double hi = 1.0 * k / n, fhi = f(hi);
    if ((flo > 0) != (fhi > 0) || fhi == 0.0) {
      double a = lo, b = hi;
      for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
        const double m = 0.5 * (a + b);
        if ((f(m) > 0) == (flo > 0)) a = m; else b = m;
      }
      return 0.5 * (a + b);
    }
    lo = hi;
    flo = fhi;
  }
  return 1.0;  // no root below 1: no stress singularity (kappa = 3, nu = 0 plane strain)
}

std::vector<Corner> singular_corners(const Scene& s, bool plane_strain) {
  const double W = s.geometry.width, H = s.geometry.height;
  auto clamped = [&](Edge e) {
    const SupportKind k = s.support(e);
    return k == SupportKind::fixed || k == SupportKind::pinned;
  };
  auto free_edge = [&](Edge e) { return s.support(e) == SupportKind::none; };
  struct C {
    double x, y;
    Edge a, b;
  };
  const C corners[4] = {{0, 0, Edge::left, Edge::bottom},
                        {W, 0, Edge::right, Edge::bottom},
                        {0, H, Edge::left, Edge::top},
                        {W, H, Edge::right, Edge::top}};
  const bool orthotropic = s.material.stiffness.has_value();
  const double lambda =
      orthotropic ? NAN : williams_clamped_free(kolosov_kappa(s.material.poisson, plane_strain));
  std::vector<Corner> out;
  if (orthotropic || lambda < 1.0)
    for (const C& c : corners)
      if ((clamped(c.a) && free_edge(c.b)) || (clamped(c.b) && free_edge(c.a)))
        out.push_back({c.x, c.y, lambda});
  for (const Bearing& b : s.bearings) {
    // The points on the edge where the plate ends (or the point itself), in body coordinates.
    const auto at = [&](double t) {
      switch (b.edge) {
        case Edge::bottom: return Corner{t, 0.0, 0.0};
        case Edge::top: return Corner{t, H, 0.0};
        case Edge::left: return Corner{0.0, t, 0.0};
        case Edge::right: return Corner{W, t, 0.0};
      }
      return Corner{t, 0.0, 0.0};
    };
    if (b.point()) {
      out.push_back(at(b.at));  // lambda = 0: Flamant
    } else {
      for (double t : {b.lo(), b.hi()}) {
        Corner c = at(t);
        c.lambda = orthotropic ? NAN : 0.5;
        out.push_back(c);
      }
    }
  }
  return out;
}

}  // namespace bbm::fem

// FEM failure modes: Q1 locking against its closed form, the clamped corner against Williams.
#include <cmath>

#include "compare/studies/failure.h"
#include "fem_reference/fem.h"
#include "fem_reference/stack.h"

namespace bbm::compare::failure {

double williams_exponent(double nu, bool plane_strain, double alpha) {
  // The eigen-equation and its root are fem_reference/corners.cc's (issue 10), one definition.
  return fem::williams_clamped_free(fem::kolosov_kappa(nu, plane_strain), alpha);
}

CornerSeries corner_series(const Scene& s, int degree, int first, int last) {
  CornerSeries c;
  // The clamped-free corner: a clamped vertical edge meeting the unsupported top edge.
  const bool left = s.support(Edge::left) == SupportKind::fixed;
  c.x = left ? 0.0 : s.geometry.width;
  c.y = s.geometry.height;
  c.williams = 1.0 - williams_exponent(s.material.poisson, s.fem.plane_strain);
  fem::SolveOptions o;
  o.degree = degree;
  o.plane_strain = s.fem.plane_strain;
  const double side = std::min(s.geometry.width, s.geometry.height);
  for (int l = first; l <= last; ++l) {
    const fem::LevelSolution sol = fem::stack::solve_level(s, l, o);
    c.levels.push_back(l);
    c.h.push_back(side / std::pow(2.0, l));
    c.sx.push_back(sol.sampler.stress(c.x, c.y)[0]);
  }
  for (size_t k = 2; k < c.sx.size(); ++k) {
    const double d0 = c.sx[k - 1] - c.sx[k - 2], d1 = c.sx[k] - c.sx[k - 1];
    c.exponent.push_back(d0 != 0 && d1 / d0 > 0 ? std::log2(d1 / d0) : NAN);
  }
  return c;
}

}  // namespace bbm::compare::failure

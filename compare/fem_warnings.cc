// Run-time warnings for the FEM's failure modes that `bbm study --failure locking` charts.
#include <cmath>
#include <iomanip>
#include <sstream>

#include "compare/fem_warnings.h"

namespace bbm::compare::failure {

namespace {
std::string num(double v, int prec = 3) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}
}  // namespace

// Derivation (dem/README.md, "Where the methods fail"). A bilinear cell [-a, a] x [-b, b] takes
// the nodal values of pure bending u = c x y, v = -(c/2)(x^2 + nu y^2) as u = c x y and v = const
// (v is the same at its four corners): so its strains are eps_x = c y, eps_y = 0 and a
// parasitic gamma_xy = c x. Per unit thickness, with int y^2 = 4 a b^3 / 3, int x^2 = 4 a^3 b / 3:
//   U_Q1    = (c^2 / 2) [E / (1 - nu^2) 4 a b^3 / 3 + G 4 a^3 b / 3],
//   U_exact = (c^2 / 2) E 4 a b^3 / 3            (sigma_y = 0: eps_y = -nu c y is free).
// Under the same moment the curvature goes as 1 / stiffness, so the deflection ratio is
// U_exact / U_Q1 = E / (E / (1 - nu^2) + G (a / b)^2), and with G / E = 1 / (2 (1 + nu)):
//   ratio = 1 / (1 / (1 - nu^2) + (a / b)^2 / (2 (1 + nu))).
// (a / b = 1, nu = 0.25: 0.682, the 68 % the fixed beam's level 0 shows.)
// Plane strain: E -> E / (1 - nu^2), nu -> nu / (1 - nu), G unchanged.
double q1_locking_ratio(double aspect, double nu, bool plane_strain) {
  const double n = plane_strain ? nu / (1.0 - nu) : nu;
  return 1.0 / (1.0 / (1.0 - n * n) + aspect * aspect / (2.0 * (1.0 + n)));
}

bool in_bending(const Scene& s) {
  // A load across the body's longer axis bends it (a beam under a transverse load); a load
  // along it (the column) does not.
  const bool long_x = s.geometry.width >= s.geometry.height;
  auto across = [&](const Vec2& q) { return long_x ? q.y != 0.0 : q.x != 0.0; };
  for (const EdgeLoad& l : s.loads)
    if (l.present && across(l.line_load)) return true;
  for (const PatchLoad& p : s.patches)
    if (across(p.line_load)) return true;
  return false;
}

std::vector<std::string> fem_warnings(const Scene& s) {
  std::vector<std::string> out;
  const double nu = s.material.poisson;
  if (s.fem.degree == 1 && in_bending(s))
    out.push_back("fem.degree = 1 in bending: Q1 locks in shear (one cell deep it gives " +
                  num(100 * q1_locking_ratio(1.0, nu, s.fem.plane_strain)) +
                  " % of the deflection, the closed form of dem/README.md, \"Where the methods "
                  "fail\"; it converges as h^2 from below): use fem.degree >= 2");
  if (s.fem.plane_strain && nu >= 0.45 && s.fem.degree <= 2)
    out.push_back("plane strain with material.poisson = " + num(nu) + " and fem.degree = " +
                  std::to_string(s.fem.degree) + ": near-incompressible, low-order elements lock "
                  "volumetrically (at nu = 0.499, L/h = 6, level 2: Q1 36 %, Q2 95 % of the "
                  "deflection); use fem.degree >= 3");
  return out;
}

}  // namespace bbm::compare::failure

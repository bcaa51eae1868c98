#include "dem/force_bounds.h"

#include <algorithm>
#include <cmath>

#include "cases/errors.h"
#include "dem/section.h"
#include "dem/stress.h"

namespace bbm::dem {

namespace {

// Sums of squares per particle and component, for the quadrature over the bonds (header).
struct Squares {
  std::vector<double> xx, xy, yx, yy;
  explicit Squares(int n) : xx(n, 0.0), xy(n, 0.0), yx(n, 0.0), yy(n, 0.0) {}
  // One bond's (or anchor's) force on particle k, its components bounded by bx, by per unit E,
  // entering component ab as coefficient c_a times F_b.
  void add(int k, double cx_for_fx, double cy_for_fx, double cx_for_fy, double cy_for_fy,
           double bx, double by) {
    xx[k] += (cx_for_fx * bx) * (cx_for_fx * bx);
    yx[k] += (cy_for_fx * bx) * (cy_for_fx * bx);
    xy[k] += (cx_for_fy * by) * (cx_for_fy * by);
    yy[k] += (cy_for_fy * by) * (cy_for_fy * by);
  }
  ParticleStress finish(const std::vector<double>& volume, double E) const {
    ParticleStress s;
    const int n = static_cast<int>(xx.size());
    for (auto* v : {&s.xx, &s.xy, &s.yx, &s.yy}) v->resize(n);
    for (int k = 0; k < n; ++k) {
      s.xx[k] = std::sqrt(xx[k]) * E / volume[k];
      s.xy[k] = std::sqrt(xy[k]) * E / volume[k];
      s.yx[k] = std::sqrt(yx[k]) * E / volume[k];
      s.yy[k] = std::sqrt(yy[k]) * E / volume[k];
    }
    return s;
  }
};

// Per particle: which translations are held (their reactions enter the consistent stress at
// the support point, dem/stress.cc) and the lever arm from the centre to that point.
struct HeldArms {
  std::vector<double> dx, dy;
  std::vector<uint8_t> hx, hy;
};
HeldArms held_arms(const Model& m) {
  const Particles& p = m.particles;
  const int n = p.size();
  HeldArms h;
  h.dx.assign(n, 0.0);
  h.dy.assign(n, 0.0);
  h.hx.assign(n, 0);
  h.hy.assign(n, 0);
  for (int k = 0; k < n; ++k) {
    h.hx[k] = m.held[3 * k];
    h.hy[k] = m.held[3 * k + 1];
    if (h.hx[k] || h.hy[k]) {
      const auto at = support_point(m, k);
      h.dx[k] = at[0] - p.x[k];
      h.dy[k] = at[1] - p.y[k];
    }
  }
  return h;
}

// The stress bars from the sums of squares: eq. (10)'s over each disc, the consistent stress's
// over each tile (none without tiles).
void finish_stress(const Model& m, const Squares& eq10, const Squares& cons, double E,
                   ForceBars& f) {
  const Particles& p = m.particles;
  const int n = p.size();
  std::vector<double> disc(n), tile(n, 1.0);
  for (int k = 0; k < n; ++k) disc[k] = M_PI * p.r[k] * p.r[k] * m.thickness;
  f.stress = eq10.finish(disc, E);
  if (static_cast<int>(m.tiles.area.size()) == n) {  // no tiles, no consistent stress
    for (int k = 0; k < n; ++k) tile[k] = m.tiles.area[k] * m.thickness;
    f.consistent = cons.finish(tile, E);
  }
}

}  // namespace

ForceBars force_bars(const Model& m, const Result& r, double E) {
  if (!m.ties.empty())
    throw MechanismError("force bars: tied DOFs carry constraint forces that are not bond "
                         "forces; no bound is derived for them");
  const Bonds& B = m.bonds;
  const Particles& p = m.particles;
  const int nb = B.size(), n = p.size();
  ForceBars f;
  f.energy_error = E;
  BondState& bs = f.bonds;
  for (auto* v : {&bs.N, &bs.V, &bs.Mi, &bs.Mj, &bs.sigma_max, &bs.sigma_min, &bs.tau, &f.fx,
                  &f.fy})
    v->resize(nb);
  const HeldArms h = held_arms(m);
  Squares eq10(n), cons(n);
  // A force F on particle k applied at lever arm s adds s_a F_b to eq. (10); the consistent stress
  // adds it too and, when the translation b is held, the reaction's -d_a F_b (the reaction is
  // K u - f on that DOF, in which this force enters with the opposite sign).
  auto enter = [&](int k, double sx, double sy, double bx, double by) {
    eq10.add(k, sx, sy, sx, sy, bx, by);
    cons.add(k, sx - (h.hx[k] ? h.dx[k] : 0.0), sy - (h.hx[k] ? h.dy[k] : 0.0),
             sx - (h.hy[k] ? h.dx[k] : 0.0), sy - (h.hy[k] ? h.dy[k] : 0.0), bx, by);
  };
  const Material& mat = m.material;
  for (int b = 0; b < nb; ++b) {
    const double l = B.l[b], EI = m.young * B.I[b];
    // Diagonal of the local stiffness (dem/beam.h): axial, transverse, rotation at an end.
    const double kN = m.young * B.A[b] / l, kV = 12 * EI / (l * l * l), kM = 4 * EI / l;
    const double c = B.c[b], s = B.s[b];
    bs.N[b] = std::sqrt(kN) * E;
    bs.V[b] = std::sqrt(kV) * E;
    bs.Mi[b] = bs.Mj[b] = std::sqrt(kM) * E;
    // sigma = N/A +- M h/(2I) at either end (eq. (7)) is the largest of four linear functionals
    // a^T k_b u_b with a = -e_N / A +- e_M h / (2I); k_b couples neither pair, so a^T k_b a is
    // kN / A^2 + kM (h / 2I)^2.
    const double w = B.h[b] / (2.0 * B.I[b]);
    bs.sigma_max[b] = bs.sigma_min[b] =
        std::sqrt(kN / (B.A[b] * B.A[b]) + kM * w * w) * E;
    bs.tau[b] = 1.5 * bs.V[b] / B.A[b];  // eq. (8): 3 |V| / (2 A)
    // The force on an end in global axes, -(c fl0 - s fl1, s fl0 + c fl1): a^T k_b a is
    // c^2 kN + s^2 kV for x and s^2 kN + c^2 kV for y.
    const double bx = std::sqrt(c * c * kN + s * s * kV), by = std::sqrt(s * s * kN + c * c * kV);
    f.fx[b] = bx * E;
    f.fy[b] = by * E;
    enter(B.i[b], B.si[b] * c, B.si[b] * s, bx, by);
    enter(B.j[b], -B.sj[b] * c, -B.sj[b] * s, bx, by);
    const auto near = [](double v, double limit, double bar) { return std::abs(v - limit) <= bar; };
    if (!r.bonds.sigma_max.empty() &&
        ((mat.tensile_strength &&
          near(r.bonds.sigma_max[b], *mat.tensile_strength, bs.sigma_max[b])) ||
         (mat.compressive_strength &&
          near(-r.bonds.sigma_min[b], *mat.compressive_strength, bs.sigma_min[b])) ||
         (mat.shear_strength && near(r.bonds.tau[b], *mat.shear_strength, bs.tau[b]))))
      ++f.uncertain_breaks;
  }
  // An anchor's force -K_a u_k on its particle, at the wall point: |g^T K_a e_k| <=
  // sqrt(K_a(g, g)) E for each axis g (its energy is a term of K's too).
  for (const Anchor& a : m.anchors)
    enter(a.particle, a.x - p.x[a.particle], a.y - p.y[a.particle], std::sqrt(a.K(0, 0)),
          std::sqrt(a.K(1, 1)));
  finish_stress(m, eq10, cons, E, f);
  return f;
}

SectionBars section_bars(const Model& m, const ForceBars& bars, double x0, double yc) {
  const Bonds& B = m.bonds;
  const Particles& p = m.particles;
  const SectionCut cut = section_cut(m, x0, yc);
  const double split = cut.split;
  double n2 = 0, v2 = 0, m2 = 0;
  for (int b = 0; b < B.size(); ++b) {
    const int i = B.i[b], j = B.j[b];
    const bool i_left = p.x[i] < split, j_left = p.x[j] < split;
    if (i_left == j_left) continue;  // as section_forces: the bonds that cross the split
    const int left = i_left ? i : j;
    const double fx = bars.fx[b], fy = bars.fy[b];
    const double mb = (i_left ? bars.bonds.Mi[b] : bars.bonds.Mj[b]) +
                      std::abs(p.x[left] - x0) * fy + std::abs(p.y[left] - yc) * fx;
    n2 += fx * fx;
    v2 += fy * fy;
    m2 += mb * mb;
  }
  // An anchor across the split: each resultant is one linear functional a^T K_a e_k of its
  // particle's error, bounded by sqrt(a^T K_a a) E (its energy is a term of K's, so it joins the
  // bonds' quadrature): a = e_x (N), e_y (V), (-(y - yc), x - x0, 1) (M).
  const double E = bars.energy_error;
  for (const Anchor& a : m.anchors) {
    const int k = a.particle;
    if ((p.x[k] < split) == (a.x < split)) continue;
    const Eigen::Vector3d am(-(p.y[k] - yc), p.x[k] - x0, 1.0);
    n2 += a.K(0, 0) * E * E;
    v2 += a.K(1, 1) * E * E;
    m2 += am.dot(a.K * am) * E * E;
  }
  return {std::sqrt(n2), std::sqrt(v2), std::sqrt(m2)};
}

}  // namespace bbm::dem

#include "dem/homogenise.h"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

#include "dem/beam.h"
#include "dem/packing.h"

namespace bbm::dem {

namespace {

// One bond of a cell's star in units of the spacing (a = 1, equal discs of radius 1/2): its
// branch vector and its height h (eq. (6) row: h = 2 lambda min(r1, r2)).
struct StarBond {
  double dx, dy, h;
};

double ideal_pitch() { return 0.5 * std::sqrt(3.0); }

// Cauchy-Born sum over the bonds of one cell (dem/README.md, "Homogenisation"): with n the
// bond's direction and t = n turned by +90 degrees, a_n = (n1^2, n2^2, n1 n2) gives n.eps.n and
// a_t = (-n1 n2, n1 n2, (n1^2 - n2^2) / 2) gives t.eps.n in Voigt strain; per unit thickness
// k_n l^2 = E_b h l and k_t l^2 = 12 E_b I / l = E_b h^3 / l, and
//   C = (1 / A_c) sum_b [k_n l^2 a_n a_n^T + k_t l^2 a_t a_t^T].
// In a Bravais lattice (one particle per cell) the particles may all turn by phi relative to
// the continuum rotation; minimising sum_b k_t l^2 (phi - a_t.eps)^2 / 2 over phi removes
// s s^T / sum_b k_t l^2, s = sum_b k_t l^2 a_t (zero for the ideal square and hexagonal stars,
// whose e^{2 i angle} sum to zero). The two-particle cell of square_centered has stars that are
// centrosymmetric and balanced the same way, so its affine state is the minimiser as it is.
LatticeConstants star_constants(const std::vector<StarBond>& star, double cell_area,
                                double E_b, bool bravais) {
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  double kt_sum = 0;
  for (const StarBond& b : star) {
    const double l = std::hypot(b.dx, b.dy), n1 = b.dx / l, n2 = b.dy / l;
    const Eigen::Vector3d an(n1 * n1, n2 * n2, n1 * n2);
    const Eigen::Vector3d at(-n1 * n2, n1 * n2, 0.5 * (n1 * n1 - n2 * n2));
    const double kn = E_b * b.h * l, kt = E_b * b.h * b.h * b.h / l;
    C += kn * an * an.transpose() + kt * at * at.transpose();
    s += kt * at;
    kt_sum += kt;
  }
  if (bravais) C -= s * s.transpose() / kt_sum;
  C /= cell_area;
  LatticeConstants out;
  out.C11 = C(0, 0);
  out.C22 = C(1, 1);
  out.C12 = C(0, 1);
  out.C66 = C(2, 2);
  return out;
}

// A strip one period (a = 1) long: particles, and bonds to a particle or its image one period
// to the right (shift +1) or left (-1).
struct Strip {
  std::vector<double> x, y, r;
  struct Bond {
    int i, j;
    double shift, weight;
  };
  std::vector<Bond> bonds;
  double depth = 0;
};

Strip make_strip(Packing kind, int rows, double small_radius, double pitch, double edge,
                 double next) {
  Strip st;
  const double c = kind == Packing::hexagonal ? pitch : 1.0;
  st.depth = rows * c;
  for (int k = 0; k <= rows; ++k) {
    st.x.push_back(kind == Packing::hexagonal && k % 2 == 1 ? 0.5 : 0.0);
    st.y.push_back(k * c);
    st.r.push_back(0.5);
  }
  auto row_weight = [&](int k) {
    if (k == 0 || k == rows) return edge;
    if (k == 1 || k == rows - 1) return next;
    return 1.0;
  };
  for (int k = 0; k <= rows; ++k) st.bonds.push_back({k, k, 1.0, row_weight(k)});
  for (int k = 0; k < rows; ++k) {
    if (kind == Packing::hexagonal) {
      // Row k + 1 sits half a spacing to the right (k even) or left (k odd) of row k.
      st.bonds.push_back({k, k + 1, 0.0, 1.0});
      st.bonds.push_back({k, k + 1, k % 2 == 0 ? -1.0 : 1.0, 1.0});
    } else {
      st.bonds.push_back({k, k + 1, 0.0, 1.0});
    }
  }
  if (kind == Packing::square_centered) {
    for (int k = 0; k < rows; ++k) {
      const int m = static_cast<int>(st.x.size());
      st.x.push_back(0.5);
      st.y.push_back((k + 0.5) * c);
      st.r.push_back(0.5 * small_radius);
      for (int q : {k, k + 1})
        for (double sh : {0.0, 1.0}) st.bonds.push_back({m, q, sh, 1.0});
    }
  }
  return st;
}

// The least energy per period of the strip under the affine field `aff` (u_x, u_y, theta at a
// point) plus a fluctuation periodic along the strip, every particle's three DOFs free but the
// first particle's translations (the strip's two rigid translations).
double strip_energy(const Strip& st, double lambda,
                    const std::function<std::array<double, 3>(double, double)>& aff) {
  const int n = 3 * static_cast<int>(st.x.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  double U0 = 0;
  for (const auto& b : st.bonds) {
    BeamSection sec = beam_section(st.r[b.i], st.r[b.j], lambda, 1.0);
    sec.A *= b.weight;
    sec.I *= b.weight;
    const double xj = st.x[b.j] + b.shift;
    const Mat6 Ke = beam_stiffness_global(1.0, sec, st.x[b.i], st.y[b.i], xj, st.y[b.j]);
    const auto ai = aff(st.x[b.i], st.y[b.i]), aj = aff(xj, st.y[b.j]);
    Vec6 d;
    d << ai[0], ai[1], ai[2], aj[0], aj[1], aj[2];
    const Vec6 Kd = Ke * d;
    U0 += 0.5 * d.dot(Kd);
    const int dof[6] = {3 * b.i, 3 * b.i + 1, 3 * b.i + 2, 3 * b.j, 3 * b.j + 1, 3 * b.j + 2};
    for (int p = 0; p < 6; ++p) {
      g[dof[p]] += Kd[p];
      for (int q = 0; q < 6; ++q) K(dof[p], dof[q]) += Ke(p, q);
    }
  }
  const Eigen::MatrixXd Kr = K.bottomRightCorner(n - 2, n - 2);
  const Eigen::VectorXd gr = g.tail(n - 2);
  return U0 - 0.5 * gr.dot(Kr.ldlt().solve(gr));
}

}  // namespace

LatticeConstants lattice_constants(Packing kind, double lambda, double bond_young,
                                   double small_radius, double row_pitch) {
  switch (kind) {
    case Packing::square:
      return star_constants({{1, 0, lambda}, {0, 1, lambda}}, 1.0, bond_young, true);
    case Packing::square_centered: {
      std::vector<StarBond> star{{1, 0, lambda}, {0, 1, lambda}};
      const double hd = lambda * small_radius;  // 2 lambda min(r, s r), r = 1/2
      for (double sx : {-0.5, 0.5})
        for (double sy : {-0.5, 0.5}) star.push_back({sx, sy, hd});
      return star_constants(star, 1.0, bond_young, false);
    }
    case Packing::hexagonal: {
      const double c = row_pitch > 0 ? row_pitch : ideal_pitch();
      return star_constants({{1, 0, lambda}, {0.5, c, lambda}, {-0.5, c, lambda}}, c,
                            bond_young, true);
    }
  }
  return {};
}

namespace {
double scene_pitch(const Scene& s) {
  return s.dem.packing == Packing::hexagonal
             ? hexagonal_row_pitch(s.geometry.height, s.dem.spacing) / s.dem.spacing
             : 1.0;
}

// Bisection for f(lambda) = 0 on [lo, hi]; f must change sign there.
bool bisect(const std::function<double(double)>& f, double lo, double hi, double& root) {
  double flo = f(lo), fhi = f(hi);
  if (!(flo * fhi <= 0)) return false;
  for (int it = 0; it < 200 && hi - lo > 1e-14; ++it) {
    const double mid = 0.5 * (lo + hi), fm = f(mid);
    if ((fm <= 0) == (flo <= 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  root = 0.5 * (lo + hi);
  return true;
}
}  // namespace

LatticeConstants scene_lattice(const Scene& s, double lambda, double bond_young) {
  return lattice_constants(s.dem.packing, lambda, bond_young, s.dem.small_radius,
                           scene_pitch(s));
}

LatticeMatch match_lattice(const Scene& s) {
  // The continuum the lattice stands for is the scene's plane: in plane strain (eps_zz = 0) the
  // in-plane law is plane stress's with E' = E / (1 - nu^2), nu' = nu / (1 - nu) (G unchanged:
  // E' / (2 (1 + nu')) = E / (2 (1 + nu))), so those are the constants to match.
  const double E0 = s.material.young, nu0 = s.material.poisson;
  const bool strain = s.fem.plane_strain;
  const double E = strain ? E0 / (1.0 - nu0 * nu0) : E0, nu = strain ? nu0 / (1.0 - nu0) : nu0;
  const double pitch = scene_pitch(s);
  auto L = [&](double lam) {
    return lattice_constants(s.dem.packing, lam, 1.0, s.dem.small_radius, pitch);
  };
  LatticeMatch m;
  std::function<double(double)> f;
  if (s.dem.packing == Packing::hexagonal) {
    m.matched = "E_x and nu_xy";
    f = [&](double lam) { return L(lam).nu_xy() - nu; };
  } else {
    m.matched = "E_x and G";
    // By value: f outlives this block (it is called by bisect below).
    const double ratio = 1.0 / (2.0 * (1.0 + nu));  // G / E of the material
    f = [&L, ratio](double lam) { return L(lam).G() / L(lam).Ex() - ratio; };
  }
  // lambda within the range dem.lambda accepts, (0, 2].
  if (!bisect(f, 1e-3, 2.0, m.lambda)) {
    // Refused rather than warned: no lambda gives this lattice the material's nu, and what the
    // mismatch does to a deflection depends on the scene (shear share, clamps), so no warning
    // could state it honestly; the square packings match E and G at any nu.
    std::ostringstream r;
    r << "the " << packing_name(s.dem.packing) << " lattice cannot match " << m.matched
      << " of a material with poisson " << nu0;
    if (strain) r << " in plane strain (fem.plane = \"strain\": nu' = nu / (1 - nu) = " << nu << ")";
    r << " for any lambda in (0, 2]";
    if (s.dem.packing == Packing::hexagonal)
      r << ": its nu_xy = (1 - lambda^2) / (3 + lambda^2) lies in (-3/7, 1/3) (dem/README.md, "
           "\"Homogenisation\"); dem.packing = \"square\" or \"square_centered\" match E_x and "
           "G at any nu";
    throw InputError(s.file, "dem.calibration", r.str());
  }
  if (strain) {
    std::ostringstream n;
    n << "plane strain: E' = E / (1 - nu^2) = " << E * 1e-9 << " GPa and nu' = nu / (1 - nu) = "
      << nu << " matched";
    m.plane = n.str();
  }
  m.bond_young = E / L(m.lambda).Ex();
  m.lattice = lattice_constants(s.dem.packing, m.lambda, m.bond_young, s.dem.small_radius,
                                pitch);
  return m;
}

StripFactors strip_factors(Packing kind, double lambda, int rows, double small_radius,
                           double row_pitch, double edge, double next) {
  if (rows < 2) throw InputError("", "dem.spacing", "a strip needs two or more rows");
  const double pitch = kind == Packing::hexagonal ? (row_pitch > 0 ? row_pitch : ideal_pitch())
                                                  : 1.0;
  const Strip st = make_strip(kind, rows, small_radius, pitch, edge, next);
  const double Ex = lattice_constants(kind, lambda, 1.0, small_radius, pitch).Ex();
  const double H = st.depth, yc = 0.5 * H;
  // Unit extension u = (x, 0), theta = 0; unit curvature u = (-x (y - yc), x^2 / 2),
  // theta = x. Each repeats its bond deformations from period to period (the field one period
  // on differs by a rigid motion), so a periodic fluctuation is exact; energy per unit length
  // is EA / 2 and EI / 2.
  const double EA = 2.0 * strip_energy(st, lambda, [](double x, double) {
    return std::array<double, 3>{x, 0.0, 0.0};
  });
  const double EI = 2.0 * strip_energy(st, lambda, [yc](double x, double y) {
    return std::array<double, 3>{-x * (y - yc), 0.5 * x * x, x};
  });
  return {EA / (Ex * H), EI / (Ex * H * H * H / 12.0)};
}

double section_delta(Packing kind, double lambda, int rows, double small_radius,
                     double row_pitch) {
  // f_I is nearly linear in delta (the edge rows' weights enter the strip's stiffness
  // linearly; only the relaxation is not): secant iteration from 0 and 0.1.
  auto g = [&](double d) {
    return strip_factors(kind, lambda, rows, small_radius, row_pitch, 0.5 - d, 1.0 + d).f_I -
           1.0;
  };
  double d0 = 0.0, d1 = 0.1, g0 = g(d0), g1 = g(d1);
  for (int it = 0; it < 50 && std::abs(g1) > 1e-13; ++it) {
    const double d2 = d1 - g1 * (d1 - d0) / (g1 - g0);
    d0 = d1;
    g0 = g1;
    d1 = d2;
    g1 = g(d1);
  }
  return d1;
}

}  // namespace bbm::dem

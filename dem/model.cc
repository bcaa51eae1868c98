#include "dem/model.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "dem/beam.h"
#include "dem/metrics.h"
#include "dem/spd_factor.h"
#include "dem/static_amg.h"
#include "dem/supports.h"

namespace bbm::dem {

namespace {

std::string where(const Particles& p, int k) {
  std::ostringstream s;
  s << "particle " << k << " at (" << p.x[k] << ", " << p.y[k] << ")";
  return s.str();
}

// Holds of each support kind, for DOFs (u_x, u_y, rotation).
std::array<bool, 3> holds(SupportKind k) {
  switch (k) {
    case SupportKind::fixed: return {true, true, true};
    case SupportKind::pinned: return {true, true, false};
    case SupportKind::roller_x: return {false, true, false};
    case SupportKind::roller_y: return {true, false, false};
    case SupportKind::none: break;
  }
  return {false, false, false};
}

// Tributary length of each particle along an edge [0, L]: from the midpoint with its previous
// neighbour (or the edge start) to the midpoint with its next one (or the edge end). They add up
// to L, so a uniform line load q gives nodal forces adding up to q L.
std::vector<double> tributary(const std::vector<double>& t, double L) {
  const size_t n = t.size();
  std::vector<double> w(n);
  for (size_t k = 0; k < n; ++k) {
    const double a = k == 0 ? 0.0 : 0.5 * (t[k - 1] + t[k]);
    const double b = k + 1 == n ? L : 0.5 * (t[k] + t[k + 1]);
    w[k] = b - a;
  }
  return w;
}

// Local end forces f_l = K_l T u_e of bond b (forces the nodes exert on the bond).
inline void bond_local_forces(const Model& m, int b, const double* u, double fl[6]) {
  const Bonds& B = m.bonds;
  const int i = B.i[b], j = B.j[b];
  const double c = B.c[b], s = B.s[b], l = B.l[b], E = m.young;
  const double ui = c * u[3 * i] + s * u[3 * i + 1], vi = -s * u[3 * i] + c * u[3 * i + 1];
  const double uj = c * u[3 * j] + s * u[3 * j + 1], vj = -s * u[3 * j] + c * u[3 * j + 1];
  const double ti = u[3 * i + 2], tj = u[3 * j + 2];
  const double a = E * B.A[b] / l, EI = E * B.I[b];
  const double c12 = 12 * EI / (l * l * l), c6 = 6 * EI / (l * l), c4 = 4 * EI / l,
               c2 = 2 * EI / l;
  // Rows of the local stiffness of dem/beam.h (eq. (6), corrected).
  fl[0] = a * (ui - uj);
  fl[3] = -fl[0];
  fl[1] = c12 * (vi - vj) + c6 * (ti + tj);
  fl[4] = -fl[1];
  fl[2] = c6 * (vi - vj) + c4 * ti + c2 * tj;
  fl[5] = c6 * (vi - vj) + c2 * ti + c4 * tj;
}

// The section policy's edge bonds (dem/README.md, "Section"): the row bonds along an edge
// (both ends on it, parallel to it) carry (1/2 - delta) of their section, the row bonds one
// row pitch inside (1 + delta). A and I scale together (h and so h/l stay): the bond is a
// thinner beam of the same proportions, and its stresses (eqs. (7)(8)) keep their meaning.
// The weight of a row bond (dir 0, along x at height q) or column bond (dir 1, along y at
// abscissa q) under the section policy: 1/2 - delta on an edge, 1 + delta one pitch inside, 1
// elsewhere (and 1 when the policy leaves the edges as built).
double edge_weight(const Scene& scene, int dir, double q) {
  const double delta = scene.dem.edge_delta[dir];
  if (!std::isfinite(delta)) return 1.0;
  const double W = scene.geometry.width, H = scene.geometry.height, a = scene.dem.spacing;
  const double tol = 0.25 * a * std::min(1.0, scene.dem.small_radius);
  // dir 0: rows along x at y = 0 and y = H; dir 1: columns along y at x = 0 and x = W.
  const double pitch = dir == 1 ? a
                       : scene.dem.packing == Packing::hexagonal ? hexagonal_row_pitch(H, a)
                                                                 : a;
  const double extent = dir == 0 ? H : W;
  const double from_edge = std::min(q, extent - q);
  if (from_edge < tol) return 0.5 - delta;
  if (std::abs(from_edge - pitch) < tol) return 1.0 + delta;
  return 1.0;
}

void size_edge_bonds(Model& m, const Scene& scene) {
  const Particles& p = m.particles;
  Bonds& B = m.bonds;
  for (int dir = 0; dir < 2; ++dir) {
    if (!std::isfinite(scene.dem.edge_delta[dir])) continue;
    for (int b = 0; b < B.size(); ++b) {
      const bool along = dir == 0 ? std::abs(B.s[b]) < 1e-9 : std::abs(B.c[b]) < 1e-9;
      if (!along) continue;
      const double w = edge_weight(scene, dir, dir == 0 ? p.y[B.i[b]] : p.x[B.i[b]]);
      B.A[b] *= w;
      B.I[b] *= w;
    }
  }
}

// The anchor of particle k to the wall point (wx, wy) (dem/README.md, "The clamp at the wall"):
// the beam element from the wall point (node 1) to the particle (node 2) with the row bond's
// section; the wall point's held DOFs are zero, its free ones condensed out (they carry no
// load): K = K22 - K2f Kff^-1 Kf2.
Anchor make_anchor(const Model& m, const Scene& scene, int k, double wx, double wy,
                   const std::array<bool, 3>& held) {
  const Particles& p = m.particles;
  Anchor a;
  a.particle = k;
  a.x = wx;
  a.y = wy;
  a.held = held;
  BeamSection sec = beam_section(p.r[k], p.r[k], m.lambda, m.thickness);
  const double w = edge_weight(scene, 0, p.y[k]);
  sec.A *= w;
  sec.I *= w;
  a.A = sec.A;
  a.I = sec.I;
  a.h = sec.h;
  const Mat6 Ke = beam_stiffness_global(m.young, sec, wx, wy, p.x[k], p.y[k]);
  std::vector<int> fr;
  for (int d = 0; d < 3; ++d)
    if (!held[d]) fr.push_back(d);
  a.K = Ke.block<3, 3>(3, 3);
  if (!fr.empty()) {
    const int nf = static_cast<int>(fr.size());
    Eigen::MatrixXd Kff(nf, nf), K2f(3, nf);
    for (int q = 0; q < nf; ++q) {
      for (int t = 0; t < nf; ++t) Kff(q, t) = Ke(fr[q], fr[t]);
      for (int d = 0; d < 3; ++d) K2f(d, q) = Ke(3 + d, fr[q]);
    }
    a.K -= K2f * Kff.ldlt().solve(K2f.transpose());
    a.K = 0.5 * (a.K + a.K.transpose()).eval();
  }
  return a;
}

}  // namespace

Model build_model(Particles particles, const BondList& list, const Scene& scene, double lambda) {
  if (!(lambda > 0.0) || !std::isfinite(lambda))
    throw InputError(scene.file, "dem.lambda", "must be > 0");
  Model m;
  m.particles = std::move(particles);
  m.young = scene.dem.bond_young.value_or(scene.material.young);
  m.thickness = scene.geometry.thickness;
  m.lambda = lambda;
  m.density = scene.material.density;
  m.material = scene.material;
  m.static_solver = scene.dem.static_solver;
  const Particles& p = m.particles;
  const int n = p.size();

  Bonds& B = m.bonds;
  const int nb = list.size();
  B.i = list.i;
  B.j = list.j;
  for (int b = 0; b < nb; ++b)  // the assembly relies on i < j
    if (B.i[b] > B.j[b]) std::swap(B.i[b], B.j[b]);
  for (auto* v : {&B.l, &B.c, &B.s, &B.A, &B.I, &B.h, &B.si, &B.sj}) v->resize(nb);
  for (int b = 0; b < nb; ++b) {
    const int i = B.i[b], j = B.j[b];
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], l = std::hypot(dx, dy);
    if (!(l > 0.0)) throw MechanismError(where(p, i) + " and particle " +
                                         std::to_string(j) + " coincide: a bond needs length");
    B.l[b] = l;
    B.c[b] = dx / l;
    B.s[b] = dy / l;
    const BeamSection sec = beam_section(p.r[i], p.r[j], lambda, m.thickness);
    B.A[b] = sec.A;
    B.I[b] = sec.I;
    B.h[b] = sec.h;
    // Contact point on the branch vector, dividing it in the ratio of the radii (at the touching
    // point for discs in contact; across the gap in proportion otherwise).
    B.si[b] = l * p.r[i] / (p.r[i] + p.r[j]);
    B.sj[b] = l * p.r[j] / (p.r[i] + p.r[j]);
  }
  size_edge_bonds(m, scene);

  m.held.assign(3 * static_cast<size_t>(n), 0);
  m.f_ext = Eigen::VectorXd::Zero(3 * n);
  for (Edge e : kAllEdges) {
    const auto& on = p.on(e);
    std::array<bool, 3> h = holds(scene.support(e));
    // The section policy frees the rotations of clamped particles: the continuum's clamp holds
    // the translations only, and held rotations add a stiff layer at the wall (dem/README.md).
    if (scene.support(e) == SupportKind::fixed && !scene.dem.clamp_holds_rotation) h[2] = false;
    const bool vertical_edge = e == Edge::left || e == Edge::right;
    const double wall = e == Edge::right ? scene.geometry.width : 0.0;
    for (int k : on) {
      // A particle on a supported vertical edge whose centre is not on it (the hexagonal odd
      // rows' end discs): anchored to the wall point at its height, not held where it is.
      if (scene.dem.wall_anchors && vertical_edge && scene.support(e) != SupportKind::none &&
          std::abs(p.x[k] - wall) > 0.25 * p.r[k]) {
        m.anchors.push_back(make_anchor(m, scene, k, wall, p.y[k], h));
        continue;
      }
      for (int d = 0; d < 3; ++d)
        if (h[d]) m.held[3 * k + d] = 1;
    }
    const EdgeLoad& load = scene.load(e);
    if (!load.present || on.empty()) continue;
    const bool vertical = e == Edge::left || e == Edge::right;
    std::vector<double> t;
    for (int k : on) t.push_back(vertical ? p.y[k] : p.x[k]);
    const std::vector<double> w = tributary(t, scene.geometry.edge_length(e));
    for (size_t q = 0; q < on.size(); ++q) {
      m.f_ext[3 * on[q]] += load.line_load.x * w[q];
      m.f_ext[3 * on[q] + 1] += load.line_load.y * w[q];
      // The tributary segment's centroid on the edge: where this share of the load acts.
      const double mid = (q == 0 ? 0.0 : 0.5 * (t[q - 1] + t[q])) + 0.5 * w[q];
      const double W = scene.geometry.width, H = scene.geometry.height;
      const double px = vertical ? (e == Edge::left ? 0.0 : W) : mid;
      const double py = vertical ? mid : (e == Edge::bottom ? 0.0 : H);
      m.loads.push_back({on[q], load.line_load.x * w[q], load.line_load.y * w[q], px, py});
      add_load_couple(m, m.loads.back());
    }
  }
  apply_bearings(m, scene);
  apply_patches(m, scene);
  m.body = scene.geometry;
  m.supports = scene.supports;
  m.tiles = power_tiles(m.particles, m.body);
  check_mechanisms(m);
  // "auto": the cheaper solve for the size (dem/static_amg.h, kAutoAmgParticles); the iterative
  // one takes no ties, so a rotating bearing plate keeps the direct one.
  m.static_solver = resolve_static_solver(m.static_solver, m.particles.size(), !m.ties.empty());
  return m;
}

Model build_model(const Scene& scene, double lambda) {
  try {
    Particles p = make_packing(scene.dem.packing, scene.geometry, scene.dem.spacing,
                               scene.dem.small_radius);
    const BondList bonds = detect_bonds(p, scene.dem.bond_tolerance);
    return build_model(std::move(p), bonds, scene, lambda);
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError(scene.file, e.key(), e.reason());
  } catch (const MechanismError& e) {
    throw MechanismError(scene.file + ": " + e.what());
  }
}

void check_mechanisms(const Model& m) {
  const Particles& p = m.particles;
  const int n = p.size();
  if (n == 0) throw MechanismError("the packing has no particles");
  std::vector<int> degree(n, 0);
  for (int b = 0; b < m.bonds.size(); ++b) {
    ++degree[m.bonds.i[b]];
    ++degree[m.bonds.j[b]];
  }
  std::vector<int> lonely;
  for (int k = 0; k < n; ++k)
    if (degree[k] == 0) lonely.push_back(k);
  if (!lonely.empty()) {
    std::string msg = std::to_string(lonely.size()) + " unbonded particle(s), first " +
                      where(p, lonely[0]) +
                      ": an unbonded particle is a mechanism (check dem.spacing and "
                      "dem.bond_tolerance)";
    throw MechanismError(msg);
  }

  // Clusters by union-find over the bonds.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (int b = 0; b < m.bonds.size(); ++b) parent[find(m.bonds.i[b])] = find(m.bonds.j[b]);

  // Per cluster, the Gram matrix of the held DOFs' rows in the rigid-mode basis
  // (t_x, t_y, theta * L): u_x = t_x - theta y, u_y = t_y + theta x, rotation = theta.
  double L = 0.0;
  for (int k = 0; k < n; ++k) L = std::max({L, std::abs(p.x[k]), std::abs(p.y[k])});
  if (L == 0.0) L = 1.0;
  std::map<int, Eigen::Matrix3d> gram;
  std::map<int, int> members;
  for (int k = 0; k < n; ++k) {
    const int root = find(k);
    auto [it, fresh] = gram.try_emplace(root, Eigen::Matrix3d::Zero());
    ++members[root];
    const Eigen::Vector3d rows[3] = {{1.0, 0.0, -p.y[k] / L}, {0.0, 1.0, p.x[k] / L},
                                     {0.0, 0.0, 1.0}};
    for (int d = 0; d < 3; ++d)
      if (m.held[3 * k + d]) it->second += rows[d] * rows[d].transpose();
  }
  // An anchor's held wall DOFs hold the rigid modes' rows at the wall point (its free ones
  // follow the cluster's rigid motion at no cost).
  for (const Anchor& a : m.anchors) {
    const Eigen::Vector3d rows[3] = {{1.0, 0.0, -a.y / L}, {0.0, 1.0, a.x / L}, {0.0, 0.0, 1.0}};
    for (int d = 0; d < 3; ++d)
      if (a.held[d]) gram[find(a.particle)] += rows[d] * rows[d].transpose();
  }
  // A tie u_s = c u_m holds the combination row(s) - c row(m) of the rigid modes.
  auto mode_row = [&](int dof) -> Eigen::Vector3d {
    const int k = dof / 3, d = dof % 3;
    return d == 0 ? Eigen::Vector3d(1.0, 0.0, -p.y[k] / L)
                  : d == 1 ? Eigen::Vector3d(0.0, 1.0, p.x[k] / L) : Eigen::Vector3d(0, 0, 1.0);
  };
  for (const Tie& t : m.ties) {
    const Eigen::Vector3d r = mode_row(t.slave) - t.c * mode_row(t.master);
    gram[find(t.slave / 3)] += r * r.transpose();
  }
  for (const auto& [root, G] : gram) {
    const std::string cluster = members.size() == 1
                                    ? std::string("the body")
                                    : "the cluster of " + std::to_string(members[root]) +
                                          " particle(s) containing " + where(p, root);
    if (G.trace() == 0.0) throw MechanismError(cluster + " has no support");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(G);
    if (es.eigenvalues()(0) <= 1e-12 * es.eigenvalues()(2)) {
      const Eigen::Vector3d mode = es.eigenvectors().col(0);
      const char* names[3] = {"translation in x", "translation in y", "rotation"};
      int dominant = 0;
      mode.cwiseAbs().maxCoeff(&dominant);
      throw MechanismError("the supports of " + cluster + " leave a free rigid-body mode (" +
                           names[dominant] + ")");
    }
  }
}

Eigen::SparseMatrix<double> assemble_stiffness(const Model& m) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(36 * static_cast<size_t>(m.bonds.size()));
  const Particles& p = m.particles;
  for (int b = 0; b < m.bonds.size(); ++b) {
    const int i = m.bonds.i[b], j = m.bonds.j[b];
    const BeamSection sec{m.bonds.A[b], m.bonds.I[b], m.bonds.h[b]};
    const Mat6 K = beam_stiffness_global(m.young, sec, p.x[i], p.y[i], p.x[j], p.y[j]);
    const int dof[6] = {3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2};
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) trip.emplace_back(dof[r], dof[c], K(r, c));
  }
  for (const Anchor& a : m.anchors)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        trip.emplace_back(3 * a.particle + r, 3 * a.particle + c, a.K(r, c));
  Eigen::SparseMatrix<double> K(m.dofs(), m.dofs());
  K.setFromTriplets(trip.begin(), trip.end());
  return K;
}

void internal_forces(const Model& m, const Eigen::VectorXd& u, Eigen::VectorXd& f) {
  f.setZero(m.dofs());
  const Bonds& B = m.bonds;
  for (int b = 0; b < B.size(); ++b) {
    double fl[6];
    bond_local_forces(m, b, u.data(), fl);
    const double c = B.c[b], s = B.s[b];
    const int i = B.i[b], j = B.j[b];
    f[3 * i] += c * fl[0] - s * fl[1];
    f[3 * i + 1] += s * fl[0] + c * fl[1];
    f[3 * i + 2] += fl[2];
    f[3 * j] += c * fl[3] - s * fl[4];
    f[3 * j + 1] += s * fl[3] + c * fl[4];
    f[3 * j + 2] += fl[5];
  }
  for (const Anchor& a : m.anchors) {
    const int k = a.particle;
    for (int r = 0; r < 3; ++r)
      f[3 * k + r] += a.K(r, 0) * u[3 * k] + a.K(r, 1) * u[3 * k + 1] + a.K(r, 2) * u[3 * k + 2];
  }
}

// The lower triangle of the free-free block of K, assembled straight into compressed columns.
// The pattern is the particle adjacency (each particle with itself and its bonded neighbours),
// 3 x 3 DOFs per pair; a held DOF has neither row nor column. Assembling in place instead of
// through triplets keeps the memory touched small, which matters on machines where a fresh page
// costs microseconds.
Eigen::SparseMatrix<double> assemble_free_lower(const Model& m, const std::vector<int>& reduced,
                                                int nf) {
  const Particles& p = m.particles;
  const Bonds& B = m.bonds;
  const int n = p.size();
  // Forward neighbours (higher index) of every particle, sorted: CSR over particles.
  std::vector<int> start(n + 1, 0);
  for (int b = 0; b < B.size(); ++b) ++start[B.i[b] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> nb(B.size());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int b = 0; b < B.size(); ++b) nb[fill[B.i[b]]++] = B.j[b];
  }
  for (int k = 0; k < n; ++k) std::sort(nb.begin() + start[k], nb.begin() + start[k + 1]);

  // Column pointers: column (k, d) holds rows (k, e >= d) and (q, e) for forward neighbours q.
  Eigen::SparseMatrix<double> K(nf, nf);
  std::vector<int> col_of(3 * static_cast<size_t>(n), -1);  // first entry of column (k, d)
  std::vector<int> outer(nf + 1, 0);
  int nnz = 0;
  for (int k = 0; k < n; ++k)
    for (int d = 0; d < 3; ++d) {
      const int C = reduced[3 * k + d];
      if (C < 0) continue;
      outer[C] = nnz;
      col_of[3 * k + d] = nnz;
      for (int e = d; e < 3; ++e) nnz += reduced[3 * k + e] >= 0;
      for (int s = start[k]; s < start[k + 1]; ++s)
        for (int e = 0; e < 3; ++e) nnz += reduced[3 * nb[s] + e] >= 0;
    }
  outer[nf] = nnz;
  K.resizeNonZeros(nnz);
  int* inner = K.innerIndexPtr();
  double* val = K.valuePtr();
  std::copy(outer.begin(), outer.end(), K.outerIndexPtr());
  // Row indices, in the same order as the counting above (ascending: reduced numbering
  // follows particle order).
  for (int k = 0; k < n; ++k)
    for (int d = 0; d < 3; ++d) {
      int at = col_of[3 * k + d];
      if (at < 0) continue;
      for (int e = d; e < 3; ++e)
        if (reduced[3 * k + e] >= 0) inner[at++] = reduced[3 * k + e];
      for (int s = start[k]; s < start[k + 1]; ++s)
        for (int e = 0; e < 3; ++e)
          if (reduced[3 * nb[s] + e] >= 0) inner[at++] = reduced[3 * nb[s] + e];
    }
  std::fill(val, val + nnz, 0.0);
  // Position of row (q, e) in column (k, d), found by a search of that column's rows.
  auto add = [&](int k, int d, int q, int e, double v) {
    const int C = reduced[3 * k + d], R = reduced[3 * q + e];
    if (C < 0 || R < 0) return;
    const int* first = inner + outer[C];
    const int* last = inner + outer[C + 1];
    val[std::lower_bound(first, last, R) - inner] += v;
  };
  for (int b = 0; b < B.size(); ++b) {
    const int i = B.i[b], j = B.j[b];
    const BeamSection sec{B.A[b], B.I[b], B.h[b]};
    const Mat6 Ke = beam_stiffness_global(m.young, sec, p.x[i], p.y[i], p.x[j], p.y[j]);
    for (int d = 0; d < 3; ++d)
      for (int e = 0; e < 3; ++e) {
        if (e >= d) {
          add(i, d, i, e, Ke(e, d));
          add(j, d, j, e, Ke(3 + e, 3 + d));
        }
        add(i, d, j, e, Ke(3 + e, d));  // i < j: the (j, i) block is below the diagonal
      }
  }
  for (const Anchor& a : m.anchors)
    for (int d = 0; d < 3; ++d)
      for (int e = d; e < 3; ++e) add(a.particle, d, a.particle, e, a.K(e, d));
  return K;
}

namespace {

// The static solve with ties: u = T x over the free DOFs (masters included), a slave row of T
// holding c at its master's column; T^T K T is symmetric positive definite when the supports
// hold every rigid mode.
Eigen::VectorXd solve_static_tied(const Model& m, StaticSolveInfo* info) {
  const int n = m.dofs();
  std::vector<int> reduced(n, -1);
  std::vector<uint8_t> is_slave(n, 0);
  for (const Tie& t : m.ties) is_slave[t.slave] = 1;
  int nf = 0;
  for (int d = 0; d < n; ++d)
    if (!m.held[d] && !is_slave[d]) reduced[d] = nf++;
  std::vector<Eigen::Triplet<double>> trip;
  for (int d = 0; d < n; ++d)
    if (reduced[d] >= 0) trip.emplace_back(d, reduced[d], 1.0);
  for (const Tie& t : m.ties) {
    if (reduced[t.master] < 0)
      throw MechanismError("a bearing plate ties a DOF to a held one (plates sharing a corner?)");
    trip.emplace_back(t.slave, reduced[t.master], t.c);
  }
  Eigen::SparseMatrix<double> T(n, nf);
  T.setFromTriplets(trip.begin(), trip.end());
  const Eigen::SparseMatrix<double> K = assemble_stiffness(m);
  const Eigen::SparseMatrix<double> Kr = T.transpose() * K * T;
  const Eigen::VectorXd rhs = T.transpose() * m.f_ext;
  const Eigen::SparseMatrix<double> Kr_lower = Kr.triangularView<Eigen::Lower>();
  const SpdFactor llt(Kr_lower, "static solve, tied stiffness");
  Eigen::VectorXd x = llt.solve(rhs);
  // One refinement step, as the untied solve: its change is the error bar (StaticSolveInfo).
  const Eigen::VectorXd dx = llt.solve(rhs - Kr * x);
  x += dx;
  const double rel = (Kr * x - rhs).norm() / std::max(rhs.norm(), 1e-300);
  if (info) {
    const double xn = x.lpNorm<Eigen::Infinity>();
    info->refinement_change = xn > 0 ? dx.lpNorm<Eigen::Infinity>() / xn : 0.0;
    info->backward_error = rel;  // relative residual here (no |K| |x| term)
  }
  if (!x.allFinite() || !(rel < 1e-8)) {
    std::ostringstream s;
    s << "static solve: relative residual " << rel << " after " << spd_factor_name()
      << " (expected < 1e-8)";
    throw SolverError(s.str());
  }
  return T * x;
}

}  // namespace

Eigen::VectorXd solve_static(const Model& m, StaticSolveInfo* info, bool estimate_condition) {
  if (m.static_solver == DemStaticSolver::amg) return solve_static_amg(m, info);
  if (!m.ties.empty()) return solve_static_tied(m, info);  // no condition estimate with ties
  const int n = m.dofs();
  std::vector<int> reduced(n, -1);
  int nf = 0;
  for (int d = 0; d < n; ++d)
    if (!m.held[d]) reduced[d] = nf++;
  const Eigen::SparseMatrix<double> K = assemble_free_lower(m, reduced, nf);
  Eigen::VectorXd rhs(nf);
  for (int d = 0; d < n; ++d)
    if (reduced[d] >= 0) rhs[reduced[d]] = m.f_ext[d];

  const SpdFactor llt(K, "static solve");
  // Judged by the normwise backward error after one step of iterative refinement, as the FEM's
  // direct solves (fem_reference/plane_elasticity.cc, solve_and_refine): eta = |f - K x| /
  // (|K| |x| + |f|) in the infinity norm, refused only beyond 1e-10 (a million round-offs). A
  // relative residual |r| / |f| is no test: slender beams (L/h >= 60) reach 1e-8 through
  // |K| |x| >> |f| while eta stays at 1e-16.
  const auto Kf = K.selfadjointView<Eigen::Lower>();
  Eigen::VectorXd x = llt.solve(rhs);
  Eigen::VectorXd r = rhs - Kf * x;
  const Eigen::VectorXd dx = llt.solve(r);
  x += dx;
  r = rhs - Kf * x;
  Eigen::VectorXd row_abs = Eigen::VectorXd::Zero(nf);  // |K| row sums from the lower triangle
  for (int c = 0; c < K.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(K, c); it; ++it) {
      row_abs[it.row()] += std::abs(it.value());
      if (it.row() != it.col()) row_abs[it.col()] += std::abs(it.value());
    }
  const double xn = x.lpNorm<Eigen::Infinity>();
  const double denom = (nf ? row_abs.maxCoeff() : 0.0) * xn + rhs.lpNorm<Eigen::Infinity>();
  const double eta = denom > 0 ? r.lpNorm<Eigen::Infinity>() / denom : 0.0;
  if (info) {
    info->backward_error = eta;
    info->refinement_change = xn > 0 ? dx.lpNorm<Eigen::Infinity>() / xn : 0.0;
    if (estimate_condition && nf > 0) {
      // Inverse iteration from a fixed start (reproducible): the Rayleigh quotient of K^-1
      // tends to 1 / lambda_min from below.
      Eigen::VectorXd v = Eigen::VectorXd::Ones(nf).normalized(), w;
      double inv_min = 0;
      for (int it = 0; it < 40; ++it) {
        w = llt.solve(v);
        const double q = v.dot(w);
        const bool settled = std::abs(q - inv_min) <= 1e-6 * q;
        inv_min = q;
        v = w.normalized();
        if (settled) break;
      }
      info->condition_estimate = row_abs.maxCoeff() * inv_min;
    }
  }
  if (!x.allFinite() || !(eta <= 1e-10)) {
    std::ostringstream s;
    s << "static solve (" << spd_factor_name() << "): backward error |f - K x| / (|K| |x| + |f|) = "
      << eta << " after one refinement step (refused above 1e-10, a million round-offs)";
    throw SolverError(s.str());
  }
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int d = 0; d < n; ++d)
    if (reduced[d] >= 0) u[d] = x[reduced[d]];
  return u;
}

Result post_process(const Model& m, const Eigen::VectorXd& u) {
  Result r;
  r.u = u;
  const Bonds& B = m.bonds;
  const Particles& p = m.particles;
  const int nb = B.size(), n = p.size();
  r.particles = n;
  r.bond_count = nb;
  BondState& bs = r.bonds;
  for (auto* v : {&bs.N, &bs.V, &bs.Mi, &bs.Mj, &bs.sigma_max, &bs.sigma_min, &bs.tau})
    v->resize(nb);
  bs.broken.assign(nb, 0);
  ParticleStress& ps = r.stress;
  for (auto* v : {&ps.xx, &ps.xy, &ps.yx, &ps.yy}) v->assign(n, 0.0);

  const Material& mat = m.material;
  for (int b = 0; b < nb; ++b) {
    double fl[6];
    bond_local_forces(m, b, u.data(), fl);
    // Section forces: tension positive; V and the end moments as the nodes act on the bond.
    bs.N[b] = -fl[0];
    bs.V[b] = fl[1];
    bs.Mi[b] = fl[2];
    bs.Mj[b] = fl[5];
    // Eq. (7): the moment is linear along the bond, so its largest magnitude is at an end.
    const double M = std::max(std::abs(fl[2]), std::abs(fl[5]));
    const double bend = M * B.h[b] / (2.0 * B.I[b]);
    bs.sigma_max[b] = bs.N[b] / B.A[b] + bend;
    bs.sigma_min[b] = bs.N[b] / B.A[b] - bend;
    // Eq. (8): peak shear stress of a rectangular section, 3 V / (2 A).
    bs.tau[b] = 1.5 * std::abs(bs.V[b]) / B.A[b];
    bs.broken[b] = (mat.tensile_strength && bs.sigma_max[b] > *mat.tensile_strength) ||
                   (mat.compressive_strength && -bs.sigma_min[b] > *mat.compressive_strength) ||
                   (mat.shear_strength && bs.tau[b] > *mat.shear_strength);

    // Eq. (10): force of the bond on each particle (minus what the node exerts on the bond)
    // times the vector from the particle's centre to the contact point.
    const double c = B.c[b], s = B.s[b];
    const int i = B.i[b], j = B.j[b];
    const double Fi[2] = {-(c * fl[0] - s * fl[1]), -(s * fl[0] + c * fl[1])};
    const double Fj[2] = {-(c * fl[3] - s * fl[4]), -(s * fl[3] + c * fl[4])};
    const double si[2] = {B.si[b] * c, B.si[b] * s};
    const double sj[2] = {-B.sj[b] * c, -B.sj[b] * s};
    ps.xx[i] += si[0] * Fi[0];
    ps.xy[i] += si[0] * Fi[1];
    ps.yx[i] += si[1] * Fi[0];
    ps.yy[i] += si[1] * Fi[1];
    ps.xx[j] += sj[0] * Fj[0];
    ps.xy[j] += sj[0] * Fj[1];
    ps.yx[j] += sj[1] * Fj[0];
    ps.yy[j] += sj[1] * Fj[1];
  }
  // Eq. (10) for the anchors: the force of the anchor on its particle, at the wall point (the
  // contact of the bond to the mirror image). Their couples, as the bonds', are left out.
  for (const Anchor& a : m.anchors) {
    const int k = a.particle;
    const Eigen::Vector3d F = -(a.K * u.segment<3>(3 * k));
    const double sx = a.x - p.x[k], sy = a.y - p.y[k];
    ps.xx[k] += sx * F[0];
    ps.xy[k] += sx * F[1];
    ps.yx[k] += sy * F[0];
    ps.yy[k] += sy * F[1];
  }
  r.consistent = consistent_stress(m, u, ps);
  for (int k = 0; k < n; ++k) {
    const double V = M_PI * p.r[k] * p.r[k] * m.thickness;  // V_p of eq. (10)
    ps.xx[k] /= V;
    ps.xy[k] /= V;
    ps.yx[k] /= V;
    ps.yy[k] /= V;
  }
  r.metrics = compute_metrics(m, r);
  return r;
}

Result run_static(const Scene& scene, double lambda) {
  const auto t0 = std::chrono::steady_clock::now();
  const Model m = build_model(scene, lambda);
  const Eigen::VectorXd u = solve_static(m);
  Result r = post_process(m, u);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace bbm::dem

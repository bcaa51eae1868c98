// Building the model of a scene (dem/model.h): bonds, edge sections, supports and anchors,
// loads, and the check that the supports leave no mechanism. Its stiffness, static solve and
// post-processing are in dem/model_solve.cc.
#include "dem/model.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "dem/beam.h"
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

// The bonds' constants: ends ordered i < j, length and direction, section (eq. (6) row) and
// contact point.
void make_bonds(Model& m, const BondList& list, double lambda) {
  const Particles& p = m.particles;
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
}

// The support of edge e: its particles' held DOFs, or an anchor to the wall for a particle off it.
void hold_edge(Model& m, const Scene& scene, Edge e) {
  const Particles& p = m.particles;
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
}

// The line load of edge e as nodal forces by tributary length, each with the point it acts at.
void load_edge(Model& m, const Scene& scene, Edge e) {
  const Particles& p = m.particles;
  const auto& on = p.on(e);
  const EdgeLoad& load = scene.load(e);
  if (!load.present || on.empty()) return;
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
  const int n = m.particles.size();

  make_bonds(m, list, lambda);
  size_edge_bonds(m, scene);

  m.held.assign(3 * static_cast<size_t>(n), 0);
  m.f_ext = Eigen::VectorXd::Zero(3 * n);
  for (Edge e : kAllEdges) {
    hold_edge(m, scene, e);
    load_edge(m, scene, e);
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

}  // namespace bbm::dem

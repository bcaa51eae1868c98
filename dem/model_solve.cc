// The model's stiffness (assembled, or bond by bond as forces), its static solve and the
// post-processing of a solution: bond forces and stresses (eqs. (7)(8)) and particle stress
// (eq. (10)). Declarations in dem/model.h; the model is built in dem/model.cc.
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

namespace bbm::dem {

namespace {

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

}  // namespace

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
  // direct solves (fem_reference/plane_elasticity_solve.cc, solve_and_refine): eta = |f - K x| /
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

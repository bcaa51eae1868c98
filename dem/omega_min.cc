#include "dem/omega_min.h"

#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dem/spd_factor.h"

namespace bbm::dem {

namespace {

using Mat3 = Eigen::Matrix3d;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The bond's stiffness blocks in global axes, from the kernel's constants (the element of
// bond_force in dem/bond_kernel.cc: local rows f_i = (N, V, M_i), f_j = (-N, -V, M_j) with
// N = EA/l du, V = 12EI/l^3 dv + 6EI/l^2 (t_i + t_j), M_i = 6EI/l^2 dv + 4EI/l t_i + 2EI/l t_j),
// rotated by R = [[c, -s, 0], [s, c, 0], [0, 0, 1]]: K_pq = R K_pq^local R^T.
struct BondBlocks {
  Mat3 ii, jj, ij;  // K_ij: rows of particle i, columns of particle j (K_ji = K_ij^T)
};
BondBlocks bond_blocks(const BondKernel& k, int t) {
  const double c = k.c[t], s = k.s[t], a = k.a[t], k12 = k.k12[t], k6 = k.k6[t];
  const double xx = c * c * a + s * s * k12, xy = c * s * (a - k12), yy = s * s * a + c * c * k12;
  BondBlocks b;
  b.ii << xx, xy, -s * k6, xy, yy, c * k6, -s * k6, c * k6, k.k4[t];
  b.jj << xx, xy, s * k6, xy, yy, -c * k6, s * k6, -c * k6, k.k4[t];
  b.ij << -xx, -xy, -s * k6, -xy, -yy, c * k6, s * k6, -c * k6, k.k2[t];
  return b;
}

// The two-level preconditioner and the coarse problem (dem/README.md, "omega_min without a
// factorisation"). Aggregates: the particles binned into square cells of about kTarget
// particles. Coarse space: each aggregate's rigid motions u = u_c + theta z x (x - x_c), written
// u_k = R_k c_A with R_k = [[1, 0, -(y - y_c)/H], [0, 1, (x - x_c)/H], [0, 0, 1/H]] (H the cell
// side, so the three columns have one scale), rows of held DOFs zero: a subspace of the free
// DOFs, so the Galerkin K_c = P^T K P, M_c = P^T M P give Rayleigh-Ritz values >= the fine ones.
// A bond inside an aggregate without held DOFs adds nothing to K_c (a rigid motion strains no
// bond): only the bonds between aggregates and those of aggregates touching a support count.
constexpr double kTarget = 24.0;

struct TwoLevel {
  const BondKernel* kernel = nullptr;
  int threads = 1;
  int n = 0;                       // particles
  std::vector<double> md;          // mass per DOF (0: held)
  std::vector<int> agg;            // aggregate of each particle
  std::vector<double> dx, dy;      // (x - x_c) / H, (y - y_c) / H
  double inv_h = 1.0;              // 1 / H: the particle's turn under the coarse rotation
  int naggr = 0;
  std::vector<int> cidx;           // 3 per aggregate: coarse index, -1 when the column is zero
  int nc = 0;
  std::vector<Mat3> dinv;          // block Jacobi: inverse of each particle's free 3x3 block
  std::unique_ptr<SpdFactor> coarse;
  std::vector<Mat3> mc;            // M_c blocks per aggregate (kept DOFs; others zero)
  mutable Eigen::VectorXd cr;      // coarse work vector

  Mat3 rigid(int k) const {  // R_k with the rows of held DOFs zeroed
    Mat3 R;
    R << 1, 0, -dy[k], 0, 1, dx[k], 0, 0, inv_h;
    for (int d = 0; d < 3; ++d)
      if (md[3 * k + d] == 0) R.row(d).setZero();
    return R;
  }
  void apply_k(const double* x, double* y) const {  // y = K x on the free DOFs
    kernel->apply(x, y, threads);
    for (int d = 0; d < 3 * n; ++d)
      if (md[d] == 0) y[d] = 0;
  }
  void smooth_add(const Eigen::VectorXd& r, double w, Eigen::VectorXd& z) const {  // z += w D^-1 r
    for (int k = 0; k < n; ++k) z.segment<3>(3 * k) += w * (dinv[k] * r.segment<3>(3 * k));
  }
  void restrict_to(const Eigen::VectorXd& r, Eigen::VectorXd& c) const {  // c = P^T r
    c.setZero(nc);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d v = rigid(k).transpose() * r.segment<3>(3 * k);
      for (int q = 0; q < 3; ++q)
        if (cidx[3 * agg[k] + q] >= 0) c[cidx[3 * agg[k] + q]] += v[q];
    }
  }
  void prolong_add(const Eigen::VectorXd& c, Eigen::VectorXd& x) const {  // x += P c
    for (int k = 0; k < n; ++k) {
      Eigen::Vector3d v;
      for (int q = 0; q < 3; ++q) {
        const int i = cidx[3 * agg[k] + q];
        v[q] = i >= 0 ? c[i] : 0.0;
      }
      x.segment<3>(3 * k) += rigid(k) * v;
    }
  }
  // z = T r: pre-smoothing, coarse correction, post-smoothing (symmetric: T is SPD because the
  // damped Jacobi weight w times lambda_max(D^-1 K) <= 2 w is below 2; see build()).
  void precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z, Eigen::VectorXd& kz) const {
    constexpr double w = 2.0 / 3.0;
    z.setZero(3 * n);
    smooth_add(r, w, z);
    apply_k(z.data(), kz.data());
    restrict_to(r - kz, cr);
    prolong_add(coarse->solve(cr), z);
    apply_k(z.data(), kz.data());
    smooth_add(r - kz, w, z);
  }
};

// Aggregates: cells of side H holding about kTarget particles; each particle's offset from its
// aggregate's centroid over H.
void make_aggregates(TwoLevel& t, const Particles& p) {
  const int n = t.n;
  const auto [xmin, xmax] = std::minmax_element(p.x.begin(), p.x.end());
  const auto [ymin, ymax] = std::minmax_element(p.y.begin(), p.y.end());
  const double W = *xmax - *xmin, Ht = *ymax - *ymin;
  double H = W > 0 && Ht > 0 ? std::sqrt(W * Ht * kTarget / n) : std::max(W, Ht) * kTarget / n;
  if (!(H > 0)) H = 1.0;
  const int ncx = W > 0 ? std::max(1, static_cast<int>(std::lround(W / H))) : 1;
  const int ncy = Ht > 0 ? std::max(1, static_cast<int>(std::lround(Ht / H))) : 1;
  std::vector<int> cell_id(static_cast<size_t>(ncx) * ncy, -1);
  t.agg.resize(n);
  for (int k = 0; k < n; ++k) {
    const int cx = W > 0 ? std::min(ncx - 1, static_cast<int>((p.x[k] - *xmin) / W * ncx)) : 0;
    const int cy = Ht > 0 ? std::min(ncy - 1, static_cast<int>((p.y[k] - *ymin) / Ht * ncy)) : 0;
    int& id = cell_id[static_cast<size_t>(cy) * ncx + cx];
    if (id < 0) id = t.naggr++;
    t.agg[k] = id;
  }
  std::vector<double> xc(t.naggr, 0.0), yc(t.naggr, 0.0), cnt(t.naggr, 0.0);
  for (int k = 0; k < n; ++k) {
    xc[t.agg[k]] += p.x[k];
    yc[t.agg[k]] += p.y[k];
    cnt[t.agg[k]] += 1;
  }
  t.inv_h = 1.0 / H;
  t.dx.resize(n);
  t.dy.resize(n);
  for (int k = 0; k < n; ++k) {
    t.dx[k] = (p.x[k] - xc[t.agg[k]] / cnt[t.agg[k]]) / H;
    t.dy[k] = (p.y[k] - yc[t.agg[k]] / cnt[t.agg[k]]) / H;
  }
}

// Coarse columns that vanish (every DOF they move held) are left out; aggregates with a
// held DOF are "touched": their internal bonds strain under the coarse motions. Also M_c.
std::vector<uint8_t> coarse_columns(TwoLevel& t) {
  const int n = t.n;
  std::vector<Eigen::Vector3d> colw(t.naggr, Eigen::Vector3d::Zero());
  std::vector<uint8_t> touched(t.naggr, 0);
  t.mc.assign(t.naggr, Mat3::Zero());
  for (int k = 0; k < n; ++k) {
    const Mat3 R = t.rigid(k);
    colw[t.agg[k]] += R.colwise().squaredNorm().transpose();
    Eigen::Vector3d mk(t.md[3 * k], t.md[3 * k + 1], t.md[3 * k + 2]);
    t.mc[t.agg[k]] += R.transpose() * mk.asDiagonal() * R;
    for (int d = 0; d < 3; ++d)
      if (t.md[3 * k + d] == 0) touched[t.agg[k]] = 1;
  }
  t.cidx.assign(3 * static_cast<size_t>(t.naggr), -1);
  for (int a = 0; a < t.naggr; ++a)
    for (int q = 0; q < 3; ++q)
      if (colw[a][q] > 0) t.cidx[3 * a + q] = t.nc++;
  return touched;
}

// The coarse stiffness's 3 x 3 blocks over the aggregates: diagonal, and one per pair of
// aggregates (A < B) a bond joins.
struct CoarseBlocks {
  std::vector<std::pair<int, int>> pairs;  // aggregate pairs (A < B) joined by a bond
  std::vector<Mat3> off, diag;
};

// The coarse stiffness, bond by bond.
CoarseBlocks coarse_blocks(const TwoLevel& t, const BondKernel& kernel,
                           const std::vector<uint8_t>& touched) {
  CoarseBlocks c;
  std::vector<std::pair<int, int>>& pairs = c.pairs;
  for (int b = 0; b < kernel.size(); ++b) {
    const int A = t.agg[kernel.i[b]], B = t.agg[kernel.j[b]];
    if (A != B) pairs.emplace_back(std::min(A, B), std::max(A, B));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  c.off.assign(pairs.size(), Mat3::Zero());
  c.diag.assign(t.naggr, Mat3::Zero());
  std::vector<Mat3>& off = c.off;
  std::vector<Mat3>& diag = c.diag;
  for (int b = 0; b < kernel.size(); ++b) {
    const int i = kernel.i[b], j = kernel.j[b], A = t.agg[i], B = t.agg[j];
    if (A == B && !touched[A]) continue;  // rigid motion of the aggregate: no strain
    const BondBlocks k = bond_blocks(kernel, b);
    const Mat3 Ri = t.rigid(i), Rj = t.rigid(j);
    const Mat3 cij = Ri.transpose() * k.ij * Rj;
    diag[A] += Ri.transpose() * k.ii * Ri;
    diag[B] += Rj.transpose() * k.jj * Rj;
    if (A == B) {
      diag[A] += cij + cij.transpose();
    } else {
      const auto at = std::lower_bound(pairs.begin(), pairs.end(),
                                       std::make_pair(std::min(A, B), std::max(A, B)));
      off[at - pairs.begin()] += A < B ? cij : Mat3(cij.transpose());
    }
  }
  for (size_t q = 0; q < kernel.anchor_particle.size(); ++q) {
    const int k = kernel.anchor_particle[q];
    const Mat3 Ka = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        kernel.anchor_K[q].data());
    const Mat3 R = t.rigid(k);
    diag[t.agg[k]] += R.transpose() * Ka * R;
  }
  return c;
}

// Block Jacobi: the inverse of each particle's 3 x 3 diagonal block over its free DOFs (zero
// rows and columns for the held ones).
void block_jacobi(TwoLevel& t, const std::vector<Mat3>& dblk) {
  const int n = t.n;
  t.dinv.resize(n);
  for (int k = 0; k < n; ++k) {
    Mat3 D = dblk[k];
    for (int d = 0; d < 3; ++d)
      if (t.md[3 * k + d] == 0) {
        D.row(d).setZero();
        D.col(d).setZero();
        D(d, d) = 1.0;
      }
    Mat3 Di = D.inverse();
    for (int d = 0; d < 3; ++d)
      if (t.md[3 * k + d] == 0) {
        Di.row(d).setZero();
        Di.col(d).setZero();
      }
    t.dinv[k] = Di;
  }
}

// K_c's lower triangle (columns ascending with the aggregates), factorised.
void factor_coarse(TwoLevel& t, const CoarseBlocks& c) {
  const std::vector<std::pair<int, int>>& pairs = c.pairs;
  std::vector<Eigen::Triplet<double>> tr;
  tr.reserve(9 * (pairs.size() + t.naggr));
  auto put = [&](int A, int B, const Mat3& blk, bool same) {
    for (int q = 0; q < 3; ++q)
      for (int r = 0; r < 3; ++r) {
        const int I = t.cidx[3 * A + q], J = t.cidx[3 * B + r];
        if (I < 0 || J < 0 || (same && I < J)) continue;
        tr.emplace_back(std::max(I, J), std::min(I, J), blk(q, r));
      }
  };
  for (int a = 0; a < t.naggr; ++a) put(a, a, c.diag[a], true);
  for (size_t q = 0; q < pairs.size(); ++q) put(pairs[q].first, pairs[q].second, c.off[q], false);
  Eigen::SparseMatrix<double> Kc(t.nc, t.nc);
  Kc.setFromTriplets(tr.begin(), tr.end());
  t.coarse = std::make_unique<SpdFactor>(Kc, "spectrum (aggregates' coarse space)");
  t.cr.resize(t.nc);
}

void build(TwoLevel& t, const Model& m, const BondKernel& kernel,
           const std::vector<Mat3>& dblk, const Eigen::VectorXd& inv_mass, int threads) {
  const Particles& p = m.particles;
  const int n = p.size();
  t.kernel = &kernel;
  t.threads = threads;
  t.n = n;
  t.md.assign(3 * static_cast<size_t>(n), 0.0);
  for (int d = 0; d < 3 * n; ++d) t.md[d] = inv_mass[d] > 0 ? 1.0 / inv_mass[d] : 0.0;
  make_aggregates(t, p);
  const std::vector<uint8_t> touched = coarse_columns(t);
  const CoarseBlocks blocks = coarse_blocks(t, kernel, touched);
  block_jacobi(t, dblk);
  factor_coarse(t, blocks);
}

// The coarse problem K_c y = lambda M_c y, lowest pair, by Lanczos on L^T K_c^-1 L
// (M_c = L L^T blockwise over each aggregate's kept columns), whose largest eigenvalue is 1 / lambda.
struct CoarseInverse {
  using Scalar = double;
  const TwoLevel* t;
  std::vector<Eigen::MatrixXd> L;      // per aggregate, over its kept columns
  std::vector<std::vector<int>> kept;  // coarse indices of the kept columns
  Eigen::Index rows() const { return t->nc; }
  Eigen::Index cols() const { return t->nc; }
  Eigen::VectorXd times_l(const Eigen::VectorXd& x, bool transpose) const {
    Eigen::VectorXd y(x.size());
    for (size_t a = 0; a < L.size(); ++a) {
      Eigen::VectorXd v(kept[a].size());
      for (size_t q = 0; q < kept[a].size(); ++q) v[q] = x[kept[a][q]];
      const Eigen::VectorXd w = transpose ? Eigen::VectorXd(L[a].transpose() * v)
                                          : Eigen::VectorXd(L[a] * v);
      for (size_t q = 0; q < kept[a].size(); ++q) y[kept[a][q]] = w[q];
    }
    return y;
  }
  Eigen::VectorXd solve_lt(const Eigen::VectorXd& x) const {  // L^-T x
    Eigen::VectorXd y(x.size());
    for (size_t a = 0; a < L.size(); ++a) {
      Eigen::VectorXd v(kept[a].size());
      for (size_t q = 0; q < kept[a].size(); ++q) v[q] = x[kept[a][q]];
      const Eigen::VectorXd w =
          L[a].triangularView<Eigen::Lower>().transpose().solve(v);
      for (size_t q = 0; q < kept[a].size(); ++q) y[kept[a][q]] = w[q];
    }
    return y;
  }
  void perform_op(const double* x, double* y) const {
    const Eigen::VectorXd lx = times_l(Eigen::Map<const Eigen::VectorXd>(x, rows()), false);
    Eigen::Map<Eigen::VectorXd>(y, rows()) = times_l(t->coarse->solve(lx), true);
  }
};

Eigen::VectorXd coarse_lowest_mode(const TwoLevel& t) {
  CoarseInverse op{&t, {}, {}};
  for (int a = 0; a < t.naggr; ++a) {
    std::vector<int> keep, idx;
    for (int q = 0; q < 3; ++q)
      if (t.cidx[3 * a + q] >= 0) {
        keep.push_back(q);
        idx.push_back(t.cidx[3 * a + q]);
      }
    Eigen::MatrixXd Mb(keep.size(), keep.size());
    for (size_t q = 0; q < keep.size(); ++q)
      for (size_t r = 0; r < keep.size(); ++r) Mb(q, r) = t.mc[a](keep[q], keep[r]);
    op.L.push_back(Mb.llt().matrixL());
    op.kept.push_back(idx);
  }
  if (t.nc == 1) return Eigen::VectorXd::Ones(1);
  const Eigen::Index ncv = std::min<Eigen::Index>(t.nc, 20);
  Spectra::SymEigsSolver<CoarseInverse> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, 1000, 1e-8);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw SolverError("spectrum: Lanczos on the coarse space did not converge");
  return op.solve_lt(eigs.eigenvectors().col(0));
}

}  // namespace

std::vector<Eigen::Matrix3d> diagonal_blocks(const BondKernel& kernel, int particles) {
  std::vector<Mat3> dblk(particles, Mat3::Zero());
  for (int b = 0; b < kernel.size(); ++b) {
    const BondBlocks k = bond_blocks(kernel, b);
    dblk[kernel.i[b]] += k.ii;
    dblk[kernel.j[b]] += k.jj;
  }
  for (size_t q = 0; q < kernel.anchor_particle.size(); ++q)
    dblk[kernel.anchor_particle[q]] += Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        kernel.anchor_K[q].data());
  return dblk;
}

double omega_max_bound(const BondKernel& kernel, const std::vector<Eigen::Matrix3d>& blocks,
                       const Eigen::VectorXd& inv_mass, int iterations) {
  // B = |M^-1/2 K M^-1/2| over the free DOFs, applied block by block: the diagonal blocks as
  // assembled (|sum over the particle's bonds|), each bond's off-diagonal block |K_ij|, which
  // is symmetric ([[xx, |xy|, |s| k6], [|xy|, yy, |c| k6], [|s| k6, |c| k6, k2]]). Held DOFs
  // have inv_mass 0, so their rows and columns drop out, as in the assembled free block.
  const int n = static_cast<int>(blocks.size()), N = 3 * n;
  const Eigen::VectorXd ism = inv_mass.cwiseSqrt();
  std::vector<Mat3> dabs(n);
  for (int k = 0; k < n; ++k) dabs[k] = blocks[k].cwiseAbs();
  Eigen::VectorXd d = (ism.array() > 0).cast<double>().matrix(), dt(N), y(N);
  double bound = INFINITY;
  for (int it = 0; it <= iterations; ++it) {
    dt = ism.cwiseProduct(d);
    for (int k = 0; k < n; ++k) y.segment<3>(3 * k) = dabs[k] * dt.segment<3>(3 * k);
    for (int b = 0; b < kernel.size(); ++b) {
      const int i = kernel.i[b], j = kernel.j[b];
      const double c = kernel.c[b], s = kernel.s[b], a = kernel.a[b], k12 = kernel.k12[b];
      const double k6 = kernel.k6[b], xx = c * c * a + s * s * k12, yy = s * s * a + c * c * k12;
      const double xy = std::abs(c * s * (a - k12)), sk = std::abs(s) * k6, ck = std::abs(c) * k6;
      const double k2 = kernel.k2[b];
      const double* di = dt.data() + 3 * i;
      const double* dj = dt.data() + 3 * j;
      double* yi = y.data() + 3 * i;
      double* yj = y.data() + 3 * j;
      yi[0] += xx * dj[0] + xy * dj[1] + sk * dj[2];
      yi[1] += xy * dj[0] + yy * dj[1] + ck * dj[2];
      yi[2] += sk * dj[0] + ck * dj[1] + k2 * dj[2];
      yj[0] += xx * di[0] + xy * di[1] + sk * di[2];
      yj[1] += xy * di[0] + yy * di[1] + ck * di[2];
      yj[2] += sk * di[0] + ck * di[1] + k2 * di[2];
    }
    // Collatz-Wielandt (dem/README.md, "Time step"): q = max_i (B d)_i / d_i >= rho(B) for
    // every positive d; the least over the iterates d <- B d / max(B d) is kept.
    double q = 0, ymin = INFINITY, ymax = 0;
    for (int e = 0; e < N; ++e) {
      if (!(ism[e] > 0)) continue;
      y[e] *= ism[e];
      q = std::max(q, y[e] / d[e]);
      ymin = std::min(ymin, y[e]);
      ymax = std::max(ymax, y[e]);
    }
    bound = std::min(bound, q);
    if (!(ymin > 0)) break;  // a zero row (never for a bonded DOF): keep the bounds so far
    for (int e = 0; e < N; ++e) d[e] = ism[e] > 0 ? y[e] / ymax : 0.0;
  }
  return std::sqrt(bound);
}

namespace {

// The M inner product (M the lumped mass per DOF, 0 on held DOFs).
struct MassDot {
  Eigen::Map<const Eigen::VectorXd> md;
  double operator()(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
    return (a.array() * md.array() * b.array()).sum();
  }
};

// LOBPCG's vectors: the iterate x, the previous direction p, the preconditioned residual w, each
// with its K times; r and kz are work vectors.
struct Lobpcg {
  Eigen::VectorXd x, kx, r, w, kw, p, kp, kz;
};

// One LOBPCG iteration (Knyazev 2001), block size 1: Rayleigh-Ritz over x, the preconditioned
// residual w = T (K x - theta M x) and the previous direction p, M-orthonormalised. Leaves the
// new x (M-normal) and p; returns the new Rayleigh quotient.
double lobpcg_step(const TwoLevel& t, const MassDot& mdot, Lobpcg& L, double theta) {
  const int N = 3 * t.n;
  const Eigen::Map<const Eigen::VectorXd>& md = mdot.md;
  Eigen::VectorXd &x = L.x, &kx = L.kx, &r = L.r, &w = L.w, &kw = L.kw, &p = L.p, &kp = L.kp,
                  &kz = L.kz;
  r = kx - theta * (md.array() * x.array()).matrix();
  t.precondition(r, w, kz);
  t.apply_k(w.data(), kw.data());
  std::vector<Eigen::VectorXd*> v{&x, &w}, kv{&kx, &kw};
  if (p.size() == N) {
    v.push_back(&p);
    kv.push_back(&kp);
  }
  int kept = 1;  // Gram-Schmidt (twice) in the M inner product; x is already M-normal
  for (size_t a = 1; a < v.size(); ++a) {
    const double before = std::sqrt(mdot(*v[a], *v[a]));
    for (int pass = 0; pass < 2; ++pass)
      for (int b = 0; b < kept; ++b) {
        const double h = mdot(*v[b], *v[a]);
        *v[a] -= h * *v[b];
        *kv[a] -= h * *kv[b];
      }
    const double after = std::sqrt(mdot(*v[a], *v[a]));
    if (!(after > 1e-10 * before)) continue;  // in the span already: drop it
    *v[a] /= after;
    *kv[a] /= after;
    if (static_cast<int>(a) != kept) {
      std::swap(*v[kept], *v[a]);
      std::swap(*kv[kept], *kv[a]);
    }
    ++kept;
  }
  Eigen::MatrixXd Hm(kept, kept);
  for (int a = 0; a < kept; ++a)
    for (int b = 0; b <= a; ++b) Hm(a, b) = Hm(b, a) = 0.5 * (v[a]->dot(*kv[b]) + v[b]->dot(*kv[a]));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hm);
  const Eigen::VectorXd c = es.eigenvectors().col(0);
  Eigen::VectorXd xn = c[0] * x, kxn = c[0] * kx;
  Eigen::VectorXd pn = Eigen::VectorXd::Zero(N), kpn = Eigen::VectorXd::Zero(N);
  for (int a = 1; a < kept; ++a) {
    pn += c[a] * *v[a];
    kpn += c[a] * *kv[a];
  }
  x = xn + pn;
  kx = kxn + kpn;
  p = std::move(pn);
  kp = std::move(kpn);
  const double nx = std::sqrt(mdot(x, x));
  x /= nx;
  kx /= nx;
  return x.dot(kx);
}

}  // namespace

OmegaMinEstimate omega_min_two_level(const Model& m, const BondKernel& kernel,
                                     const std::vector<Eigen::Matrix3d>& blocks,
                                     const Eigen::VectorXd& inv_mass, double tol, int threads) {
  OmegaMinEstimate est;
  const auto t0 = Clock::now();
  TwoLevel t;
  build(t, m, kernel, blocks, inv_mass, threads);
  est.coarse_rows = t.nc;
  const int N = 3 * t.n;
  const MassDot mdot{Eigen::Map<const Eigen::VectorXd>(t.md.data(), N)};
  // The start: the coarse space's lowest mode, prolonged (its Rayleigh quotient is the coarse
  // eigenvalue, >= omega_min^2).
  Lobpcg L{Eigen::VectorXd::Zero(N), Eigen::VectorXd(N), Eigen::VectorXd(N), Eigen::VectorXd(N),
           Eigen::VectorXd(N), Eigen::VectorXd(), Eigen::VectorXd(), Eigen::VectorXd(N)};
  Eigen::VectorXd &x = L.x, &kx = L.kx;
  t.prolong_add(coarse_lowest_mode(t), x);
  est.coarse_s = seconds_since(t0);
  const auto t1 = Clock::now();
  x /= std::sqrt(mdot(x, x));
  t.apply_k(x.data(), kx.data());
  double theta = x.dot(kx), dlast = NAN, qlast = NAN;
  constexpr int kMaxIterations = 200;
  // The lower end lies kMargin estimated errors below theta. The rate estimate assumes the
  // decrease goes on shrinking at its latest pace; LOBPCG slows down as the components it
  // resolves fast are gone, and on the small lattices of the tests the decrease still to come
  // at the stop was up to 2.5 e (hexagonal 1.2 x 0.4 m beam at spacing 0.1): hence 10.
  constexpr double kMargin = 10.0;
  for (int it = 1; it <= kMaxIterations; ++it) {
    const double theta_new = lobpcg_step(t, mdot, L, theta);
    // Remaining error from the rate: successive decreases d_k shrinking by q per iteration
    // leave sum_{j>k} d_j = d_k q / (1 - q); q the larger of the last two ratios.
    const double d = theta - theta_new;
    theta = theta_new;
    est.iterations = it;
    if (!(d > 1e-15 * theta)) {  // no decrease left above round-off
      if (it >= 3) {
        est.theta_error = 1e-15 * theta;
        est.converged = true;
        break;
      }
      continue;
    }
    const double q = d / dlast;
    if (std::isfinite(q) && std::isfinite(qlast) && q < 1 && qlast < 1) {
      const double qq = std::max(q, qlast);
      est.theta_error = d * qq / (1 - qq);
      if (est.theta_error <= tol * theta) {
        est.converged = true;
        dlast = d;
        break;
      }
    }
    qlast = q;
    dlast = d;
  }
  // The bound from above is the Rayleigh quotient of x itself, K x recomputed.
  t.apply_k(x.data(), kx.data());
  theta = x.dot(kx) / mdot(x, x);
  est.omega_upper = std::sqrt(theta);
  est.omega_lower = std::sqrt(std::max(0.0, theta - kMargin * est.theta_error));
  est.iterate_s = seconds_since(t1);
  return est;
}

}  // namespace bbm::dem

// The bond kernel (BondKernel: per-bond constants, slabs, the force pass) and the model as an
// ExplicitSystem built on it (lumped masses): what the explicit integrator (dem/integrate.cc)
// steps. Declarations in dem/explicit.h.
#include "dem/explicit.h"

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace bbm::dem {

// ---------------------------------------------------------------------------------------------
// The bond kernel.

BondKernel BondKernel::build(const Model& m) {
  const Bonds& B = m.bonds;
  const Particles& p = m.particles;
  const int nb = B.size(), n = p.size();
  BondKernel k;
  k.dofs = m.dofs();

  // Slabs across the longer axis, each wider than the longest bond's extent along it.
  const auto [xmin, xmax] = std::minmax_element(p.x.begin(), p.x.end());
  const auto [ymin, ymax] = std::minmax_element(p.y.begin(), p.y.end());
  const bool along_x = (*xmax - *xmin) >= (*ymax - *ymin);
  const std::vector<double>& t = along_x ? p.x : p.y;
  const double lo = along_x ? *xmin : *ymin, extent = along_x ? *xmax - *xmin : *ymax - *ymin;
  double reach = 0;
  for (int b = 0; b < nb; ++b) reach = std::max(reach, std::abs(t[B.j[b]] - t[B.i[b]]));
  constexpr int kMaxBands = 16;
  k.bands = reach > 0 ? std::max(1, std::min(kMaxBands, static_cast<int>(extent / (1.01 * reach))))
                      : 1;
  std::vector<int> band(n);
  for (int q = 0; q < n; ++q)
    band[q] = std::min(k.bands - 1, static_cast<int>((t[q] - lo) / extent * k.bands));
  if (extent == 0) std::fill(band.begin(), band.end(), 0);

  std::vector<int> group(nb);
  for (int b = 0; b < nb; ++b) {
    const int bi = band[B.i[b]], bj = band[B.j[b]];
    if (std::abs(bi - bj) > 1)
      throw SolverError("bond kernel: a bond spans more than two slabs");  // cannot happen
    group[b] = bi == bj ? bi : k.bands + std::min(bi, bj);
  }
  std::vector<int> order(nb);
  for (int b = 0; b < nb; ++b) order[b] = b;
  // By group, then by first particle: each group walks memory forwards.
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    return group[x] != group[y] ? group[x] < group[y] : B.i[x] < B.i[y];
  });
  const int ngroups = 2 * k.bands - 1;
  k.group_start.assign(ngroups + 1, 0);
  for (int b = 0; b < nb; ++b) ++k.group_start[group[b] + 1];
  for (int g = 0; g < ngroups; ++g) k.group_start[g + 1] += k.group_start[g];
  k.band_dof_start.assign(k.bands + 1, 0);
  for (int q = 0; q < n; ++q) k.band_dof_start[band[q] + 1] += 3;
  for (int g = 0; g < k.bands; ++g) k.band_dof_start[g + 1] += k.band_dof_start[g];
  k.band_dofs.resize(3 * static_cast<size_t>(n));
  {
    std::vector<int> fill(k.band_dof_start.begin(), k.band_dof_start.end() - 1);
    for (int q = 0; q < n; ++q)
      for (int d = 0; d < 3; ++d) k.band_dofs[fill[band[q]]++] = 3 * q + d;
  }

  for (auto* v : {&k.c, &k.s, &k.a, &k.k12, &k.k6, &k.k4, &k.k2}) v->resize(nb);
  k.i.resize(nb);
  k.j.resize(nb);
  for (int q = 0; q < nb; ++q) {
    const int b = order[q];
    const double l = B.l[b], EI = m.young * B.I[b];
    k.i[q] = B.i[b];
    k.j[q] = B.j[b];
    k.c[q] = B.c[b];
    k.s[q] = B.s[b];
    k.a[q] = m.young * B.A[b] / l;
    k.k12[q] = 12.0 * EI / (l * l * l);
    k.k6[q] = 6.0 * EI / (l * l);
    k.k4[q] = 4.0 * EI / l;
    k.k2[q] = 2.0 * EI / l;
  }
  for (const Anchor& a : m.anchors) {
    k.anchor_particle.push_back(a.particle);
    std::array<double, 9> K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K[3 * r + c] = a.K(r, c);
    k.anchor_K.push_back(K);
  }
  return k;
}

namespace {

// One bond: local end forces from the corrected eq. (6) stiffness (dem/beam.h), rotated back and
// added to both particles. Same arithmetic as Model's internal_forces.
inline void bond_force(const BondKernel& k, int t, const double* __restrict w,
                       double* __restrict f) {
  const int i = k.i[t], j = k.j[t];
  const double c = k.c[t], s = k.s[t];
  const double* wi = w + 3 * i;
  const double* wj = w + 3 * j;
  const double du = c * (wi[0] - wj[0]) + s * (wi[1] - wj[1]);
  const double dv = -s * (wi[0] - wj[0]) + c * (wi[1] - wj[1]);
  const double ti = wi[2], tj = wj[2];
  const double N = k.a[t] * du;                           // f_l[0] = -f_l[3]
  const double V = k.k12[t] * dv + k.k6[t] * (ti + tj);   // f_l[1] = -f_l[4]
  const double Mi = k.k6[t] * dv + k.k4[t] * ti + k.k2[t] * tj;
  const double Mj = k.k6[t] * dv + k.k2[t] * ti + k.k4[t] * tj;
  const double fx = c * N - s * V, fy = s * N + c * V;
  double* fi = f + 3 * i;
  double* fj = f + 3 * j;
  fi[0] += fx;
  fi[1] += fy;
  fi[2] += Mi;
  fj[0] -= fx;
  fj[1] -= fy;
  fj[2] += Mj;
}

}  // namespace

void BondKernel::apply(const double* w, double* f, int threads) const {
  const int nb = bands;
  // Phase 0: zero and sum the internal bonds of each slab; phases 1 and 2: the interfaces
  // starting at even and at odd slabs. The serial path runs the same order.
  auto slab = [&](int g) {
    for (int q = band_dof_start[g]; q < band_dof_start[g + 1]; ++q) f[band_dofs[q]] = 0.0;
    for (int t = group_start[g]; t < group_start[g + 1]; ++t) bond_force(*this, t, w, f);
  };
  auto interface = [&](int k) {
    for (int t = group_start[nb + k]; t < group_start[nb + k + 1]; ++t) bond_force(*this, t, w, f);
  };
#ifdef _OPENMP
  if (threads != 1 && nb > 1) {
    const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel num_threads(nt)
    {
#pragma omp for schedule(static)
      for (int g = 0; g < nb; ++g) slab(g);
#pragma omp for schedule(static)
      for (int k = 0; k < nb - 1; k += 2) interface(k);
#pragma omp for schedule(static)
      for (int k = 1; k < nb - 1; k += 2) interface(k);
    }
    apply_anchors(w, f);
    return;
  }
#endif
  for (int g = 0; g < nb; ++g) slab(g);
  for (int k = 0; k < nb - 1; k += 2) interface(k);
  for (int k = 1; k < nb - 1; k += 2) interface(k);
  apply_anchors(w, f);
}

void BondKernel::apply_anchors(const double* w, double* f) const {
  // Serial, after the bonds, in the model's order: a few per clamped edge.
  for (size_t q = 0; q < anchor_particle.size(); ++q) {
    const int k = anchor_particle[q];
    const double* K = anchor_K[q].data();
    for (int r = 0; r < 3; ++r)
      f[3 * k + r] +=
          K[3 * r] * w[3 * k] + K[3 * r + 1] * w[3 * k + 1] + K[3 * r + 2] * w[3 * k + 2];
  }
}

// ---------------------------------------------------------------------------------------------
// The model as the integrator's system.

ExplicitSystem explicit_system(const Model& m, const BondKernel& kernel, int threads) {
  ExplicitSystem sys;
  const Particles& p = m.particles;
  const int n = p.size();
  sys.dofs = m.dofs();
  sys.inv_mass = Eigen::VectorXd::Zero(sys.dofs);
  sys.residual_weight = Eigen::VectorXd::Ones(sys.dofs);
  for (int k = 0; k < n; ++k) {
    const double mass = m.density * M_PI * p.r[k] * p.r[k] * m.thickness;
    const double inertia = 0.5 * mass * p.r[k] * p.r[k];  // solid disc
    const double inv[3] = {1.0 / mass, 1.0 / mass, 1.0 / inertia};
    for (int d = 0; d < 3; ++d)
      if (!m.held[3 * k + d]) sys.inv_mass[3 * k + d] = inv[d];
    sys.residual_weight[3 * k + 2] = 1.0 / p.r[k];  // a moment over r is a force
  }
  sys.f_ext = m.f_ext;
  const BondKernel* k = &kernel;
  sys.stiffness_times = [k, threads](const double* w, double* f) { k->apply(w, f, threads); };
  if (kernel.bands > 1) {
    sys.part_start = kernel.band_dof_start;
    sys.part_dofs = kernel.band_dofs;
  }
  return sys;
}

}  // namespace bbm::dem

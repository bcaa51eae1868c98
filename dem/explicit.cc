#include "dem/explicit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace bbm::dem {

const char* integrator_name(Integrator s) {
  return s == Integrator::central_difference ? "central_difference" : "printed_eq2_4";
}

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::converged: return "converged";
    case Outcome::max_steps: return "max_steps";
    case Outcome::unstable: return "unstable";
  }
  return "?";
}

double critical_omega_dt(Integrator s, double zeta) {
  if (s == Integrator::central_difference)
    return 2.0 * (std::sqrt(1.0 + zeta * zeta) - zeta);  // 1 + tr + det >= 0
  // Printed scheme: det <= 1 needs W <= 4 zeta; 1 + tr + det >= 0 needs zeta W <= 1.
  if (zeta <= 0.0) return 0.0;
  return std::min(4.0 * zeta, 1.0 / zeta);
}

double critical_dt(Integrator s, const Damping& d, double omega_min, double omega_max) {
  double best = INFINITY;
  const int n = 200;
  for (int k = 0; k <= n; ++k) {
    const double w = omega_min * std::pow(omega_max / omega_min, static_cast<double>(k) / n);
    best = std::min(best, critical_omega_dt(s, d.zeta(w)) / w);
  }
  return best;
}

double predicted_radius(Integrator s, const Damping& d, double dt, double omega_min,
                        double omega_max) {
  double worst = 0;
  const int n = 200;
  for (int k = 0; k <= n; ++k) {
    const double w = omega_min * std::pow(omega_max / omega_min, static_cast<double>(k) / n);
    worst = std::max(worst, amplification_radius(s, w * dt, d.zeta(w)));
  }
  return worst;
}

double amplification_radius(Integrator s, double W, double zeta) {
  double tr, det;
  if (s == Integrator::central_difference) {
    tr = 2.0 - W * W - 2.0 * zeta * W;
    det = 1.0 - 2.0 * zeta * W;
  } else {
    tr = 2.0 - 0.5 * W * W - 2.0 * zeta * W;
    det = 1.0 - 2.0 * zeta * W + 0.5 * W * W;
  }
  const double disc = tr * tr - 4.0 * det;
  if (disc >= 0.0) {
    const double r = std::sqrt(disc);
    return std::max(std::abs(0.5 * (tr + r)), std::abs(0.5 * (tr - r)));
  }
  return std::sqrt(det);  // complex pair: |z|^2 = det
}

double optimal_steps(double omega_min, double omega_max, double tol) {
  const double rho = (omega_max - omega_min) / (omega_max + omega_min);
  return std::log(tol) / std::log(rho);
}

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
// The integrator.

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

ExplicitStats integrate(const ExplicitSystem& sys, const ExplicitOptions& o, Eigen::VectorXd& u,
                        Eigen::VectorXd& v) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = sys.dofs;
  if (!(o.dt > 0.0) || !std::isfinite(o.dt)) throw SolverError("explicit: dt must be > 0");
  const double dt = o.dt, alpha = o.damping.alpha, beta = o.damping.beta;
  const int nt = std::max(1, o.threads);
  const Eigen::VectorXd& im = sys.inv_mass;
  const double* fe = sys.f_ext.data();
  const double fnorm = sys.f_ext.cwiseProduct(sys.residual_weight)
                           .cwiseProduct((im.array() > 0).cast<double>().matrix())
                           .norm();
  if (!(fnorm > 0.0)) throw SolverError("explicit: no load on a free DOF");
  if (u.size() != n) u = Eigen::VectorXd::Zero(n);
  if (v.size() != n) v = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd a(n), w(n), f(n), vh(n);
  ExplicitStats st;

  // An elementwise pass over every DOF: on more than one thread slab by slab as the kernel
  // (ExplicitSystem::part_start), else by index. Same values either way.
  const int parts = static_cast<int>(sys.part_start.size()) - 1;
  auto for_each_dof = [&](auto&& body) {
    if (nt > 1 && parts > 0) {
      const int* start = sys.part_start.data();
      const int32_t* dofs = sys.part_dofs.data();
#pragma omp parallel for num_threads(nt) schedule(static)
      for (int g = 0; g < parts; ++g)
        for (int q = start[g]; q < start[g + 1]; ++q) body(dofs[q]);
      return;
    }
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
    for (int d = 0; d < n; ++d) body(d);
  };

  // A sum over every DOF, deterministic on any thread count: per slab in the slab's DOF order,
  // the slabs' sums then added in slab order (one thread or many: the same order). Without
  // slabs, one sum in DOF order.
  std::vector<double> partial(std::max(parts, 0));
  auto sum_dofs = [&](auto&& term) {
    double t = 0;
    if (parts > 0) {
      const int* start = sys.part_start.data();
      const int32_t* dofs = sys.part_dofs.data();
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
      for (int g = 0; g < parts; ++g) {
        double sg = 0;
        for (int q = start[g]; q < start[g + 1]; ++q) sg += term(dofs[q]);
        partial[g] = sg;
      }
      for (int g = 0; g < parts; ++g) t += partial[g];
      return t;
    }
    for (int d = 0; d < n; ++d) t += term(d);
    return t;
  };

  // Relative residual |f_ext - K u| / |f_ext| over free DOFs, weighted; `ku` is K u. A
  // non-finite u or v anywhere makes it NaN (the state check rides on the same pass, so the
  // check step needs no serial scan of the state).
  const double* rw = sys.residual_weight.data();
  auto residual = [&](const Eigen::VectorXd& ku) {
    const double r2 = sum_dofs([&](int d) {
      const double bad = std::isfinite(u[d]) && std::isfinite(v[d]) ? 0.0 : NAN;
      if (!(im[d] > 0)) return bad;
      const double rd = (fe[d] - ku[d]) * rw[d];
      return rd * rd + bad;
    });
    return std::sqrt(r2) / fnorm;
  };
  // An instability ends the run (no throw): the caller reports it and fails the run.
  bool unstable = false;
  auto fail = [&](long step, const std::string& why) {
    std::ostringstream s;
    s << "explicit " << integrator_name(o.scheme) << " run unstable at step " << step << " ("
      << why << "): dt = " << dt << " s";
    if (o.dt_over_crit > 0) s << " = " << o.dt_over_crit << " dt_crit";
    s << ", damping alpha = " << alpha << " 1/s, beta = " << beta << " s";
    st.failure = s.str();
    unstable = true;
  };

  // Initial acceleration from the state given.
  for (int d = 0; d < n; ++d) w[d] = u[d] + beta * v[d];
  sys.stiffness_times(w.data(), f.data());
  for (int d = 0; d < n; ++d) a[d] = im[d] * (fe[d] - f[d]) - (im[d] > 0 ? alpha * v[d] : 0.0);
  double r = residual(f);  // exact when beta = 0 or v = 0 (from rest)
  st.history.emplace_back(0, r);
  const double blowup = o.blowup_factor * std::max(1.0, r);

  // Window maxima of the residual for the slow-growth test (dem/README.md, "Instability").
  std::vector<double> window_max;
  long window_start = 0;
  double current_max = 0;
  auto growing = [&](long step) {
    current_max = std::max(current_max, r);
    if (o.growth_window <= 0 || step - window_start < o.growth_window) return false;
    window_max.push_back(current_max);
    current_max = 0;
    window_start = step;
    const size_t k = window_max.size();
    if (k < 3) return false;
    const double best = *std::min_element(window_max.begin(), window_max.end() - 1);
    // Round-off floor: a relative residual near 1e-13 wanders; it is not a growing mode.
    return window_max[k - 1] > window_max[k - 2] && window_max[k - 2] > window_max[k - 3] &&
           window_max[k - 1] > 2.0 * best && window_max[k - 1] > 1e-10;
  };

  // Residual check at `step` (f = K u when beta == 0); true when the run stops (converged or
  // unstable).
  Eigen::VectorXd ku;
  auto check = [&](long step) {
    if (beta != 0.0) {
      ku.resize(n);
      sys.stiffness_times(u.data(), ku.data());
    }
    r = residual(beta != 0.0 ? ku : f);
    st.history.emplace_back(step, r);
    if (!std::isfinite(r)) {  // includes a non-finite u or v (residual)
      fail(step, "non-finite state");
      return true;
    }
    if (r > blowup) {
      std::ostringstream s;
      s << "residual grew to " << r << " times the load";
      fail(step, s.str());
      return true;
    }
    if (growing(step)) {
      const double best = *std::min_element(window_max.begin(), window_max.end() - 1);
      std::ostringstream s;
      s << "slow growth: the largest residual of two successive windows of " << o.growth_window
        << " steps rose to " << window_max.back() << ", " << window_max.back() / best
        << " times the smallest window's " << best;
      fail(step, s.str());
      return true;
    }
    if (o.on_check) o.on_check(step, r);
    if (r < o.residual_tol) {
      st.converged = true;
      return true;
    }
    return false;
  };
  auto frame_due = [&](long step) {
    return o.frame_every > 0 && o.on_frame && step % o.frame_every == 0;
  };

  long step = 0;
  if (o.scheme == Integrator::central_difference) {
    // Velocity Verlet in its leapfrog form: the state is (u_n, vh = v_{n-1/2}); the damping
    // force uses vh. Between checks one fused pass does a_n, v_{n+1/2} and u_{n+1}; at a check
    // or frame the integer-step velocity v_n = v_{n-1/2} + dt/2 a_n is formed as well.
#pragma omp parallel for num_threads(nt) if (nt > 1) schedule(static)
    for (int d = 0; d < n; ++d) {
      vh[d] = v[d] + 0.5 * dt * a[d];
      u[d] += dt * vh[d];
    }
    while (step < o.max_steps) {
      ++step;
      const double* wp = u.data();
      if (beta != 0.0) {
        for_each_dof([&](int d) { w[d] = u[d] + beta * vh[d]; });
        wp = w.data();
      }
      sys.stiffness_times(wp, f.data());
      const bool checking = step % o.check_every == 0 || step == o.max_steps;
      if (!checking && !frame_due(step)) {
        for_each_dof([&](int d) {
          const double acc = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * vh[d] : 0.0;
          vh[d] += dt * acc;
          u[d] += dt * vh[d];
        });
        continue;
      }
      for_each_dof([&](int d) {
        a[d] = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * vh[d] : 0.0;
        v[d] = vh[d] + 0.5 * dt * a[d];
      });
      if (frame_due(step)) o.on_frame(step, u, v);
      if (checking) {
        if (check(step)) break;
        if (step == o.max_steps) break;
      }
      for_each_dof([&](int d) {
        vh[d] += dt * a[d];
        u[d] += dt * vh[d];
      });
    }
  } else {
    while (step < o.max_steps) {
      ++step;
      // Eqs. (2)-(4) as printed: u with the old velocity and acceleration, v by forward Euler.
      for_each_dof([&](int d) {
        u[d] += dt * v[d] + 0.5 * dt * dt * a[d];
        v[d] += dt * a[d];
        w[d] = u[d] + beta * v[d];
      });
      sys.stiffness_times(w.data(), f.data());
      for_each_dof(
          [&](int d) { a[d] = im[d] > 0 ? im[d] * (fe[d] - f[d]) - alpha * v[d] : 0.0; });
      if (frame_due(step)) o.on_frame(step, u, v);
      if (step % o.check_every != 0 && step != o.max_steps) continue;
      if (check(step)) break;
    }
  }
  st.outcome = unstable ? Outcome::unstable
                        : st.converged ? Outcome::converged : Outcome::max_steps;
  st.steps = step;
  st.residual = r;
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

std::string ExplicitRun::failure_message(const std::string& case_name, double residual_tol,
                                         long max_steps) const {
  if (!failed()) return "";
  std::ostringstream s;
  s.precision(3);
  s << case_name << ": ";
  if (stats.outcome == Outcome::unstable) {
    s << stats.failure << "; predicted amplification " << std::setprecision(8)
      << predicted_radius << std::setprecision(3) << " per step"
      << (predicted_radius > 1.0 ? " (> 1: the time step and damping have a growing mode)"
                                 : "")
      << "; lower dem.dt or dem.dt_factor, or raise dem.beta";
  } else {
    s << "explicit " << integrator_name(scheme) << " run stopped at dem.max_steps = "
      << max_steps << " with relative residual " << std::scientific << stats.residual
      << " above dem.residual_tol = " << residual_tol << std::defaultfloat
      << " (the heavy-ball optimum on this spectrum needs about " << std::lround(optimal_steps)
      << " steps); raise dem.max_steps or dem.residual_tol";
  }
  return s.str();
}

ExplicitRun run_explicit(const Scene& scene, double lambda, Integrator scheme, int threads,
                         const std::function<void(ExplicitOptions&, const Model&)>& tune,
                         OmegaMinMethod omega_min) {
  const auto t0 = std::chrono::steady_clock::now();
  ExplicitRun run;
  run.model = build_model(scene, lambda);
  const Model& m = run.model;
  run.scheme = scheme;
  const BondKernel kernel = BondKernel::build(m);
  run.spectrum = estimate_spectrum(m, kernel, omega_min, threads);
  const Spectrum& sp = run.spectrum;
  run.damping = scene_damping(scene, scheme, sp);
  run.dt_crit = critical_dt(scheme, run.damping, sp.omega_min, sp.omega_max);
  run.dt = scene.dem.dt ? *scene.dem.dt : scene.dem.dt_factor * run.dt_crit;
  run.optimal_steps = optimal_steps(sp.omega_min, sp.omega_max, scene.dem.residual_tol);
  const ExplicitSystem sys = explicit_system(m, kernel, threads);
  ExplicitOptions o;
  o.scheme = scheme;
  o.dt = run.dt;
  o.damping = run.damping;
  o.residual_tol = scene.dem.residual_tol;
  o.max_steps = scene.dem.max_steps;
  o.threads = threads;
  o.dt_over_crit = run.dt / run.dt_crit;
  // Half the longest natural period, in steps, and at least ten residual checks.
  o.growth_window = std::max<long>(10L * o.check_every,
                                   std::lround(M_PI / (sp.omega_min * run.dt)));
  if (tune) tune(o, m);
  run.dt = o.dt;
  o.dt_over_crit = o.dt / run.dt_crit;
  run.predicted_radius = predicted_radius(scheme, o.damping, o.dt, sp.omega_min, sp.omega_max);
  // The residual falls by about the spectral radius rho per step, so reaching the tolerance takes
  // about ln(tol) / ln(rho) steps. The estimate rests on the spectrum's bounds, good to a few
  // per cent; a run that would need a hundred times dem.max_steps cannot end converged, and is
  // refused before it starts (a dem.dt of 1e-30 s once ran 117 s to say so).
  // A radius of exactly 1 is a step so small that the damping's decay rounds away.
  if (run.predicted_radius > 0 && run.predicted_radius <= 1) {
    const double needed = run.predicted_radius < 1
                              ? std::log(o.residual_tol) / std::log(run.predicted_radius)
                              : INFINITY;
    if (needed > 100.0 * static_cast<double>(o.max_steps)) {
      std::ostringstream why;
      why << "the explicit run would need ";
      if (std::isfinite(needed))
        why << "about " << std::setprecision(3) << needed << " steps";
      else
        why << "unboundedly many steps (its damping's decay per step rounds to nothing)";
      why << " to settle to dem.residual_tol (dt = " << std::setprecision(3) << o.dt << " s = "
          << o.dt / run.dt_crit << " dt_crit), more than a hundred times dem.max_steps = "
          << o.max_steps << ": raise dem.dt (or leave it out for dem.dt_factor) or dem.max_steps";
      throw InputError(scene.file, scene.dem.dt ? "dem.dt" : "dem.max_steps", why.str());
    }
  }
  Eigen::VectorXd u, v;
  run.setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.stats = integrate(sys, o, u, v);
  run.velocity = v;
  if (u.allFinite()) {
    run.result = post_process(m, u);
    // The error bound of dem/README.md: e = u - u* = -K^-1 r on the free DOFs, so
    // |e|_M = |(M^-1/2 K M^-1/2)^-1 M^-1/2 r| <= |M^-1/2 r| / omega_min^2.
    Eigen::VectorXd ku(m.dofs());
    kernel.apply(u.data(), ku.data(), threads);
    double r2 = 0, min_mass = INFINITY;
    for (int d = 0; d < m.dofs(); ++d) {
      if (sys.inv_mass[d] == 0) continue;
      const double rd = m.f_ext[d] - ku[d];
      r2 += rd * rd * sys.inv_mass[d];
      if (d % 3 != 2) min_mass = std::min(min_mass, 1.0 / sys.inv_mass[d]);
    }
    run.error_m_norm = std::sqrt(r2) / (sp.omega_min * sp.omega_min);
    // In the energy norm: |e|_K^2 = r^T K^-1 r = s^T S^-1 s <= |s|^2 / omega_min^2, s = M^-1/2 r.
    run.energy_error = std::sqrt(r2) / sp.omega_min;
    run.translation_error = run.error_m_norm / std::sqrt(min_mass);
  } else {
    run.result.u = Eigen::VectorXd::Zero(m.dofs());  // nothing finite to report
    run.result.particles = m.particles.size();
    run.result.bond_count = m.bonds.size();
  }
  run.result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

}  // namespace bbm::dem

#include "dem/static_amg.h"

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <vector>

#include "cases/errors.h"
#include "dem/amg_api.h"

#ifndef BBM_DEM_AMG_LIBRARY
#define BBM_DEM_AMG_LIBRARY "libbbm_dem_amg.so"
#endif

namespace bbm::dem {

namespace fs = std::filesystem;

namespace {

const BbmAmgApi* g_api = nullptr;
std::mutex g_mutex;

// Beside this executable (build/bin/../lib, where CMake puts it), else where it was built: as
// the FEM's loader (fem_reference/stack.cc).
std::string library_path() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path p =
        exe.parent_path().parent_path() / "lib" / fs::path(BBM_DEM_AMG_LIBRARY).filename();
    if (fs::exists(p, ec)) return p.string();
  }
  return BBM_DEM_AMG_LIBRARY;
}

const BbmAmgApi& api() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_api) return *g_api;
  const std::string path = library_path();
  // RTLD_GLOBAL: Open MPI's components find their symbols.
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!h)
    throw SolverError("static solve (amg): cannot load the multigrid library " + path + ": " +
                      dlerror());
  using Entry = const BbmAmgApi* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(h, "bbm_dem_amg_api"));
  if (!entry) throw SolverError("static solve (amg): " + path + " has no bbm_dem_amg_api");
  const BbmAmgApi* a = entry();
  if (a->version != kBbmAmgApiVersion)
    throw SolverError("static solve (amg): " + path + " is of another build");
  g_api = a;
  return *g_api;
}

struct Csr {  // both triangles, compressed rows
  int n = 0;
  std::vector<int> ptr, col;
  std::vector<double> val;
  void apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int k = ptr[i]; k < ptr[i + 1]; ++k) s += val[k] * x[col[k]];
      y[i] = s;
    }
  }
};

// K over all DOFs with the held ones' rows and columns zeroed but for the diagonal: on the free
// DOFs the same system as the reduced one, and a held DOF's equation d_i u_i = 0.
Csr assemble_dirichlet(const Model& m) {
  const int n = m.dofs();
  std::vector<int> all(n);
  for (int d = 0; d < n; ++d) all[d] = d;
  const Eigen::SparseMatrix<double> L = assemble_free_lower(m, all, n);
  auto keep = [&](int r, int c) { return r == c || (!m.held[r] && !m.held[c]); };
  Csr A;
  A.n = n;
  A.ptr.assign(n + 1, 0);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it)
      if (keep(it.row(), c)) {
        ++A.ptr[it.row() + 1];
        if (it.row() != c) ++A.ptr[c + 1];
      }
  for (int i = 0; i < n; ++i) A.ptr[i + 1] += A.ptr[i];
  A.col.resize(A.ptr[n]);
  A.val.resize(A.ptr[n]);
  // Column c of the lower triangle lists rows r >= c ascending; row r receives (r, c) in
  // ascending c, and row c the mirrored (c, r) after its own diagonal, so every row ends sorted.
  std::vector<int> fill(A.ptr.begin(), A.ptr.end() - 1);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it) {
      const int r = it.row();
      if (!keep(r, c)) continue;
      A.col[fill[r]] = c;
      A.val[fill[r]++] = it.value();
      if (r != c) {
        A.col[fill[c]] = r;
        A.val[fill[c]++] = it.value();
      }
    }
  return A;
}

// Rigid-body modes of the lattice (n x 3, column-major): translations x, y and the rotation
// about the centroid, u = (-(y - yc), x - xc) with theta = 1 (a rigid rotation turns every
// particle by the same angle).
std::vector<double> rigid_modes(const Model& m) {
  const int np = m.particles.size(), n = 3 * np;
  double xc = 0, yc = 0;
  for (int k = 0; k < np; ++k) xc += m.particles.x[k], yc += m.particles.y[k];
  xc /= std::max(np, 1);
  yc /= std::max(np, 1);
  std::vector<double> ns(3 * static_cast<size_t>(n), 0.0);
  for (int k = 0; k < np; ++k) {
    ns[3 * k] = 1.0;
    ns[n + 3 * k + 1] = 1.0;
    ns[2 * static_cast<size_t>(n) + 3 * k] = -(m.particles.y[k] - yc);
    ns[2 * static_cast<size_t>(n) + 3 * k + 1] = m.particles.x[k] - xc;
    ns[2 * static_cast<size_t>(n) + 3 * k + 2] = 1.0;
  }
  return ns;
}

struct Preconditioner {
  const BbmAmgApi* a = nullptr;
  void* h = nullptr;
  ~Preconditioner() {
    if (h) a->destroy(h);
  }
  void operator()(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    a->apply(h, r.data(), z.data());
  }
};

struct Pcg {
  Eigen::VectorXd x;
  int iterations = 0;
  double rho = NAN, mu_min = NAN, bx = NAN, eps = NAN;
  // The two-iteration change estimate (header), relative to the largest translation for the
  // translations and to the largest rotation for the rotations (two units, two scales).
  double change = NAN, change_rotation = NAN;
};

// max |v_d| over the translations (d % 3 != 2) and over the rotations.
std::pair<double, double> max_by_kind(const Eigen::VectorXd& v) {
  double t = 0, r = 0;
  for (Eigen::Index d = 0; d < v.size(); ++d)
    (d % 3 == 2 ? r : t) = std::max(d % 3 == 2 ? r : t, std::abs(v[d]));
  return {t, r};
}

// PCG from zero. Stops when `done(it)` says so after an iteration; records eps_k (header) and,
// from the third iteration, the two-iteration change estimate.
template <class Done>
Pcg pcg(const Csr& A, const Eigen::VectorXd& b, const Preconditioner& M, Done done,
        const char* what) {
  const int n = A.n;
  Pcg R;
  R.x = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd r = b, z(n), q(n);
  M(r, z);
  Eigen::VectorXd p = z;
  double rho = r.dot(z);
  std::vector<double> alphas, betas, eps;
  // x_{k-2} and x_{k-1}, allocated once (a fresh vector per iteration costs its page faults).
  Eigen::VectorXd older = R.x, old = R.x;
  for (int k = 0; k < kAmgMaxIterations; ++k) {
    if (!(rho > 0)) break;  // r = 0 (exact) or a preconditioner that is not positive definite
    A.apply(p, q);
    const double pq = p.dot(q);
    if (!(pq > 0))
      throw SolverError(std::string("static solve (amg, ") + what +
                        "): p^T K p <= 0 (the stiffness is not positive definite)");
    const double alpha = rho / pq;
    older.swap(old);
    old = R.x;  // older = x_{k-1}, old = x_k; after the update, older is x_{(k+1)-2}
    R.x += alpha * p;
    r -= alpha * q;
    M(r, z);
    const double rho_new = r.dot(z);
    if (!(rho_new >= 0))
      throw SolverError(std::string("static solve (amg, ") + what +
                        "): r^T M^-1 r < 0 (the multigrid cycle is not positive definite)");
    const double beta = rho_new / rho;
    alphas.push_back(alpha);
    betas.push_back(beta);
    // CG's Lanczos tridiagonal of M^-1 K: T_jj = 1/alpha_j + beta_{j-1}/alpha_{j-1},
    // T_{j,j+1} = sqrt(beta_j)/alpha_j (Saad, Iterative Methods, 2nd ed., sec. 6.7.3).
    const int m = static_cast<int>(alphas.size());
    Eigen::VectorXd diag(m), off(std::max(m - 1, 1));
    for (int j = 0; j < m; ++j) {
      diag[j] = 1.0 / alphas[j] + (j > 0 ? betas[j - 1] / alphas[j - 1] : 0.0);
      if (j + 1 < m) off[j] = std::sqrt(betas[j]) / alphas[j];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
    es.computeFromTridiagonal(diag, off.head(m - 1), Eigen::EigenvaluesOnly);
    R.mu_min = es.eigenvalues()[0];
    R.iterations = k + 1;
    R.rho = rho_new;
    R.bx = b.dot(R.x);
    R.eps = std::sqrt(rho_new / (R.mu_min * R.bx));
    eps.push_back(R.eps);
    R.change = R.change_rotation = NAN;
    if (m >= 3) {
      const double qk = eps[m - 1] / eps[m - 3];
      const auto [xt, xr] = max_by_kind(R.x);
      const auto [dt, dr] = max_by_kind(R.x - older);
      if (qk < 1 && xt > 0) {
        R.change = dt / xt * qk / (1 - qk);
        R.change_rotation = xr > 0 ? dr / xr * qk / (1 - qk) : 0.0;
      }
    }
    rho = rho_new;
    if (done(R)) return R;
    p = z + beta * p;
  }
  if (rho == 0) return R;
  std::ostringstream s;
  s << "static solve (amg, " << what << "): PCG did not reach its tolerance in "
    << kAmgMaxIterations << " iterations (relative energy error estimate " << R.eps << ")";
  throw SolverError(s.str());
}

// What the iteration leaves: the solution and its bars (dem/static_amg.h, StaticSolveInfo).
struct AmgSolution {
  Eigen::VectorXd x;
  double eps = 0, change = 0, bar = 0, bar_rotation = 0, dual = 0, energy_norm = 0;
  int iterations = 0;
};

// The primal PCG to the tolerance and the point-compliance PCG that bounds the error at the
// largest displacement; x = 0 and no bars for a system without load.
AmgSolution iterate(const Csr& A, const Eigen::VectorXd& b, const Preconditioner& M,
                    double tolerance) {
  const int n = A.n;
  AmgSolution s;
  s.x = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd& x = s.x;
  if (b.lpNorm<Eigen::Infinity>() > 0) {
    const Pcg R = pcg(A, b, M,
                      [tolerance](const Pcg& r) {
                        return r.eps <= tolerance && std::isfinite(r.change);
                      },
                      "primal");
    x = R.x;
    s.iterations = R.iterations;
    s.eps = R.eps;
    s.change = R.change;
    s.energy_norm = std::sqrt(R.rho / R.mu_min);  // ||x - x_k||_K, step 1 of the stop rule
    // The error where the displacement is largest, bounded through the point compliance
    // C = g^T K^-1 g of that DOF (g its unit vector): |g^T e| <= sqrt(C) ||e||_K (Cauchy-Schwarz
    // in the energy inner product), with ||e||_K^2 <= rho / mu_min. C from a second, loose PCG
    // (K w = g): C = g^T w_k + ||w - w_k||_K^2 <= g^T w_k + rho'_k / mu'_min, an upper bound at
    // any iteration; 1 % on C is enough for an error bar.
    int at = 0;
    for (int d = 0; d < n; ++d)
      if (d % 3 != 2 && std::abs(x[d]) > std::abs(x[at])) at = d;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
    g[at] = 1.0;
    const Pcg W = pcg(A, g, M,
                      [](const Pcg& r) { return r.rho / r.mu_min <= 1e-2 * r.bx; },
                      "point compliance");
    const double C = W.bx + W.rho / W.mu_min;
    s.dual = W.iterations;
    const double at_largest = std::sqrt(C) * std::sqrt(R.rho / R.mu_min) / std::abs(x[at]);
    s.bar = std::max({s.eps, s.change, at_largest});
    s.bar_rotation = std::max(s.eps, R.change_rotation);
  }
  return s;
}

// The normwise backward error, as the direct solve reports it (model_solve.cc).
double normwise_backward_error(const Model& m, const Csr& A, const Eigen::VectorXd& b,
                               const Eigen::VectorXd& x) {
  const int n = A.n;
  Eigen::VectorXd r(n);
  A.apply(x, r);
  r = b - r;
  double row_abs = 0, rn = 0;
  for (int i = 0; i < n; ++i) {
    if (m.held[i]) continue;
    double s = 0;
    for (int k = A.ptr[i]; k < A.ptr[i + 1]; ++k) s += std::abs(A.val[k]);
    row_abs = std::max(row_abs, s);
    rn = std::max(rn, std::abs(r[i]));
  }
  const double denom = row_abs * x.lpNorm<Eigen::Infinity>() + b.lpNorm<Eigen::Infinity>();
  return denom > 0 ? rn / denom : 0.0;
}

}  // namespace

bool amg_loaded() { return g_api != nullptr; }

Eigen::VectorXd solve_static_amg(const Model& m, StaticSolveInfo* info, double tolerance) {
  if (!m.ties.empty())
    throw MechanismError("dem.static_solver = \"amg\" takes no tied DOFs (rotating bearing "
                         "plates): use \"direct\"");
  const auto t0 = std::chrono::steady_clock::now();
  const int n = m.dofs();
  const Csr A = assemble_dirichlet(m);
  Eigen::VectorXd b(n);
  for (int d = 0; d < n; ++d) b[d] = m.held[d] ? 0.0 : m.f_ext[d];
  const std::vector<double> modes = rigid_modes(m);
  Preconditioner M;
  M.a = &api();
  char err[512] = {0};
  M.h = M.a->create(n, A.ptr.data(), A.col.data(), A.val.data(), 3, 3, modes.data(), err,
                    sizeof err);
  if (!M.h) throw SolverError(std::string("static solve (amg): Trilinos ML: ") + err);
  const auto t1 = std::chrono::steady_clock::now();

  AmgSolution s = iterate(A, b, M, tolerance);
  Eigen::VectorXd& x = s.x;
  const auto t2 = std::chrono::steady_clock::now();
  for (int d = 0; d < n; ++d)
    if (m.held[d]) x[d] = 0.0;

  const double eta = normwise_backward_error(m, A, b, x);
  if (!x.allFinite())
    throw SolverError("static solve (amg): the iteration produced non-finite displacements");
  if (info) {
    info->backward_error = eta;
    info->refinement_change = NAN;  // no refinement step: the iteration's bar below
    info->iterations = s.iterations;
    info->dual_iterations = static_cast<int>(s.dual);
    info->levels = M.a->levels(M.h);
    info->energy_error = s.eps;
    info->iterative_error = s.bar;
    info->rotation_error = s.bar_rotation;
    info->energy_norm_error = s.energy_norm;
    info->setup_s = std::chrono::duration<double>(t1 - t0).count();
    info->iterate_s = std::chrono::duration<double>(t2 - t1).count();
  }
  return std::move(s.x);
}

}  // namespace bbm::dem

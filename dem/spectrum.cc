// The explicit solver's spectrum (dem/README.md, "Time step, damping, and the bound we compare
// with"): omega_max, a proven upper bound (Collatz-Wielandt on |M^-1/2 K M^-1/2|); omega_min,
// by default without a factorisation (dem/omega_min.h), or by shift-invert Lanczos on CHOLMOD's
// factor of K (the exact path, kept for the tests and as the fallback); and the damping chosen
// from them.
#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dem/explicit.h"
#include "dem/omega_min.h"
#include "dem/spd_factor.h"

namespace bbm::dem {
// ---------------------------------------------------------------------------------------------
// Spectrum.

namespace {

// y = M^-1/2 K M^-1/2 x on the free DOFs (its largest eigenvalue is omega_max^2).
struct ScaledStiffness {
  using Scalar = double;
  const BondKernel* kernel;
  std::vector<int> free;       // free DOF -> global DOF
  Eigen::VectorXd inv_sqrt_m;  // per free DOF
  mutable Eigen::VectorXd w, f;
  Eigen::Index rows() const { return static_cast<Eigen::Index>(free.size()); }
  Eigen::Index cols() const { return rows(); }
  void perform_op(const double* x, double* y) const {
    w.setZero();
    for (size_t q = 0; q < free.size(); ++q) w[free[q]] = inv_sqrt_m[q] * x[q];
    kernel->apply(w.data(), f.data(), 1);
    for (size_t q = 0; q < free.size(); ++q) y[q] = inv_sqrt_m[q] * f[free[q]];
  }
};

// y = M^1/2 K^-1 M^1/2 x on the free DOFs (its largest eigenvalue is 1 / omega_min^2).
struct InverseScaledStiffness {
  using Scalar = double;
  const SpdFactor* llt;
  Eigen::VectorXd sqrt_m;
  Eigen::Index rows() const { return sqrt_m.size(); }
  Eigen::Index cols() const { return rows(); }
  void perform_op(const double* x, double* y) const {
    const Eigen::VectorXd b = sqrt_m.cwiseProduct(Eigen::Map<const Eigen::VectorXd>(x, rows()));
    Eigen::Map<Eigen::VectorXd>(y, rows()) = sqrt_m.cwiseProduct(llt->solve(b));
  }
};

}  // namespace

double omega_max_bound(const Eigen::SparseMatrix<double>& K_lower, const Eigen::VectorXd& inv_sqrt_m,
                       int iterations) {
  // B = |M^-1/2 K M^-1/2| entrywise, from the lower triangle (B symmetric, nonnegative).
  const Eigen::Index n = K_lower.rows();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(2 * static_cast<size_t>(K_lower.nonZeros()));
  for (int c = 0; c < K_lower.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(K_lower, c); it; ++it) {
      const double v = std::abs(it.value()) * inv_sqrt_m[it.row()] * inv_sqrt_m[c];
      t.emplace_back(it.row(), c, v);
      if (it.row() != c) t.emplace_back(c, it.row(), v);
    }
  Eigen::SparseMatrix<double> B(n, n);
  B.setFromTriplets(t.begin(), t.end());
  // Collatz-Wielandt: for every positive d, rho(B) <= max_i (B d)_i / d_i; d = 1 is Gershgorin's
  // row sum. Every iterate d <- B d / |B d| is positive and gives another such bound; the least
  // is kept. Power iteration drives it down towards rho(B).
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n), y(n);
  double bound = INFINITY;
  for (int k = 0; k <= iterations; ++k) {
    y = B * d;
    double q = 0;
    for (Eigen::Index i = 0; i < n; ++i) q = std::max(q, y[i] / d[i]);
    bound = std::min(bound, q);
    const double ymin = y.minCoeff(), ymax = y.maxCoeff();
    if (!(ymin > 0)) break;  // a zero row (never for a bonded DOF): keep the bounds so far
    d = y / ymax;
  }
  return std::sqrt(bound);
}

namespace {
// The DOFs the explicit solver moves (finite mass) and M^-1/2 on them, as both spectrum
// estimates need them: free DOF -> global DOF, global DOF -> free index (-1: held).
struct FreeDofs {
  std::vector<int> free, reduced;
  Eigen::VectorXd inv_sqrt_m;
};
FreeDofs free_dofs(const Model& m, const BondKernel& kernel) {
  const ExplicitSystem sys = explicit_system(m, kernel, 1);
  FreeDofs fd;
  fd.reduced.assign(m.dofs(), -1);
  std::vector<double> ism;
  for (int d = 0; d < m.dofs(); ++d)
    if (sys.inv_mass[d] > 0) {
      fd.reduced[d] = static_cast<int>(fd.free.size());
      fd.free.push_back(d);
      ism.push_back(std::sqrt(sys.inv_mass[d]));
    }
  fd.inv_sqrt_m = Eigen::Map<Eigen::VectorXd>(ism.data(), static_cast<Eigen::Index>(ism.size()));
  if (fd.free.size() < 3) throw SolverError("spectrum: fewer than three free DOFs");
  return fd;
}
}  // namespace

double omega_max_ritz(const Model& m, const BondKernel& kernel) {
  const FreeDofs fd = free_dofs(m, kernel);
  ScaledStiffness op;
  op.kernel = &kernel;
  op.w = Eigen::VectorXd::Zero(m.dofs());
  op.f = Eigen::VectorXd::Zero(m.dofs());
  op.free = fd.free;
  op.inv_sqrt_m = fd.inv_sqrt_m;
  const Eigen::Index nf = op.rows();
  const Eigen::Index ncv = std::min<Eigen::Index>(nf, 20);
  Spectra::SymEigsSolver<ScaledStiffness> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, 5000, 1e-10);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw SolverError("spectrum: the Lanczos iteration for omega_max did not converge");
  return std::sqrt(eigs.eigenvalues()[0]);
}

Spectrum estimate_spectrum(const Model& m) { return estimate_spectrum(m, BondKernel::build(m)); }

Spectrum estimate_spectrum(const Model& m, const BondKernel& kernel, OmegaMinMethod method,
                           int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  Spectrum sp;
  // What both estimates share: the lumped masses of the explicit system and K's diagonal blocks
  // (the bound's diagonal, the two-level smoother); K itself is applied bond by bond, as in
  // the time loop, and assembled only for the factorisation.
  const ExplicitSystem sys = explicit_system(m, kernel, 1);
  const std::vector<Eigen::Matrix3d> blocks = diagonal_blocks(kernel, m.particles.size());
  // omega_max: a proven upper bound (dem/README.md, "Time step"), so dt_factor * dt_crit is a
  // stable step whatever the lattice.
  sp.omega_max = omega_max_bound(kernel, blocks, sys.inv_mass, 30);
  sp.omega_max_method = "collatz-wielandt bound";
  sp.omega_max_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto tn = std::chrono::steady_clock::now();
  if (method == OmegaMinMethod::two_level) {
    // An estimated error of 1e-5 in omega^2, the lower end ten such errors below: a width of
    // 5e-5 in omega, and the steps move by about that (dem/README.md).
    const OmegaMinEstimate e = omega_min_two_level(m, kernel, blocks, sys.inv_mass, 1e-5, threads);
    if (e.converged) {
      sp.omega_min = e.omega_lower;
      sp.omega_min_upper = e.omega_upper;
      sp.omega_min_error = (e.omega_upper - e.omega_lower) / e.omega_lower;
      sp.omega_min_iterations = e.iterations;
      sp.omega_min_method = "lobpcg two-level";
    } else {
      method = OmegaMinMethod::factorisation;  // the budget ran out: the exact path decides
    }
  }
  if (method == OmegaMinMethod::factorisation) {
    // Lanczos on the inverse operator (shift-invert at zero), CHOLMOD's factor.
    const FreeDofs fd = free_dofs(m, kernel);
    const Eigen::Index nf = fd.inv_sqrt_m.size();
    const Eigen::SparseMatrix<double> K =
        assemble_free_lower(m, fd.reduced, static_cast<int>(nf));
    const SpdFactor llt(K, "spectrum");
    InverseScaledStiffness inv;
    inv.llt = &llt;
    inv.sqrt_m = fd.inv_sqrt_m.cwiseInverse();
    const Eigen::Index ncv = std::min<Eigen::Index>(nf, 20);
    Spectra::SymEigsSolver<InverseScaledStiffness> eigs(inv, 1, ncv);
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestAlge, 1000, 1e-6);
    if (eigs.info() != Spectra::CompInfo::Successful)
      throw SolverError("spectrum: Lanczos for the lowest frequency did not converge");
    sp.omega_min = 1.0 / std::sqrt(eigs.eigenvalues()[0]);
    sp.omega_min_upper = sp.omega_min;
    sp.omega_min_error = 1e-6;  // Lanczos' tolerance in 1 / omega^2
    sp.omega_min_method = "shift-invert lanczos (cholmod)";
  }
  sp.omega_min_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tn).count();
  sp.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sp;
}

Damping default_damping(Integrator s, const Spectrum& sp) {
  Damping d;
  d.alpha = 2.0 * sp.omega_min * sp.omega_max / (sp.omega_min + sp.omega_max);
  if (s == Integrator::printed_eq2_4) d.beta = 1.0 / sp.omega_max;
  return d;
}

Damping scene_damping(const Scene& scene, Integrator s, const Spectrum& sp) {
  Damping d = default_damping(s, sp);
  if (scene.dem.alpha) d.alpha = *scene.dem.alpha;
  if (scene.dem.damping_ratio) d.alpha = 2.0 * *scene.dem.damping_ratio * sp.omega_min;
  if (scene.dem.beta) d.beta = *scene.dem.beta;
  return d;
}

}  // namespace bbm::dem

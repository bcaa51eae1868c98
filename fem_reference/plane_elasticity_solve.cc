// Plane elasticity with deal.II: the solve of an assembled level. Serial: a sparse direct
// factorisation (CHOLMOD or UMFPACK), one step of iterative refinement and the backward error
// that judges it, and an estimate of cond(K); MPI: Trilinos CG with ML AMG.
#include <deal.II/base/utilities.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fem_reference/fem.h"
#include "fem_reference/plane_elasticity_internal.h"

#include <Eigen/CholmodSupport>
#include <omp.h>
#include <Eigen/Sparse>

namespace bbm::fem {

namespace {

// K u = rhs by CHOLMOD's supernodal Cholesky (K is symmetric positive definite once the
// constraints are applied). The upper triangle of deal.II's CSR rows is the lower triangle in
// compressed columns, copied straight into Eigen's arrays (no triplets: on this machine fresh
// memory is expensive). The factor is kept for the refinement step.
class CholmodFactor {
 public:
  // `hint` says what a failure most likely is (the caller knows the body).
  CholmodFactor(const SparseMatrix<double>& K, const std::string& hint) {
    const SparsityPattern& sp = K.get_sparsity_pattern();
    const int n = static_cast<int>(K.m());
    Eigen::SparseMatrix<double> L(n, n);
    std::vector<int> outer(n + 1, 0);
    for (int r = 0; r < n; ++r) {
      int count = 0;
      for (auto it = sp.begin(r); it != sp.end(r); ++it)
        count += static_cast<int>(it->column()) >= r;
      outer[r + 1] = outer[r] + count;
    }
    L.resizeNonZeros(outer[n]);
    std::copy(outer.begin(), outer.end(), L.outerIndexPtr());
    std::vector<std::pair<int, double>> row;
    for (int r = 0; r < n; ++r) {
      row.clear();
      for (auto it = K.begin(r); it != K.end(r); ++it)
        if (static_cast<int>(it->column()) >= r) row.emplace_back(it->column(), it->value());
      std::sort(row.begin(), row.end());
      for (size_t k = 0; k < row.size(); ++k) {
        L.innerIndexPtr()[outer[r] + k] = row[k].first;
        L.valuePtr()[outer[r] + k] = row[k].second;
      }
    }
    // On one thread, as the DEM's factor (dem/spd_factor.cc says why: CHOLMOD's loops ask
    // for four threads whatever the machine has).
    if (omp_in_parallel()) {
      chol_.compute(L);
    } else {
#pragma omp teams num_teams(1) thread_limit(1)
      chol_.compute(L);
    }
    if (chol_.info() != Eigen::Success)
      throw SolverError("FEM: CHOLMOD Cholesky failed: the stiffness is not positive definite in "
                        "floating point. The supports hold every rigid-body mode (checked when "
                        "the scene was read), so this is round-off, not a mechanism: " + hint);
  }
  void solve(const Vector<double>& b, Vector<double>& x) const {
    const int n = static_cast<int>(b.size());
    Eigen::Map<const Eigen::VectorXd> bb(b.begin(), n);
    Eigen::Map<Eigen::VectorXd>(x.begin(), n) = chol_.solve(bb);
  }

 private:
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> chol_;
};

// A direct solve judged by its backward error. After x = K^-1 f, one step of iterative
// refinement (r = f - K x, x += K^-1 r with the same factor), then the normwise backward error
//   eta = |f - K x| / (|K| |x| + |f|)      (infinity norms; Rigal and Gaches),
// the smallest relative perturbation of K and f for which x is the exact solution. A
// backward-stable factorisation of a positive definite K gives eta of a few unit round-offs
// (1.1e-16) whatever K's condition number; slender beams (L/h = 200, cond(K) ~ 1e11) included,
// whose relative residual |r| / |f| can still be 1e-8 because |K| |x| >> |f|. It is refused
// only beyond 1e-10, a million round-offs: what a breakdown (a pivot lost to cancellation, an
// indefinite K, a NaN) gives, not what a working solve gives. The constrained rows are part of
// the system solved (their diagonal and zero right-hand side), so they count.
constexpr double kBackwardErrorLimit = 1e-10;

// The 2-norm condition number of K (symmetric positive definite), estimated as
// |K|_inf / lambda_min with lambda_min from inverse iteration on the factor, started from the
// solution (a beam's load excites its lowest modes, so a few steps converge): the Rayleigh
// quotient bounds lambda_min from above and |K|_inf bounds lambda_max, so with the iteration
// converged the estimate is an upper bound of cond_2(K). It sets the round-off a level's values
// carry: K is assembled in floating point (entries off by about eps |K|), and a relative
// perturbation eps of K moves x by up to cond(K) eps, whichever solver then factors it.
template <class Solve>
double condition_estimate(const SparseMatrix<double>& K, const Vector<double>& x0,
                          const Solve& direct) {
  Vector<double> v(x0), w(x0.size());
  if (!(v.l2_norm() > 0)) v = 1.0;
  v /= v.l2_norm();
  double lambda = INFINITY;
  for (int it = 0; it < 6; ++it) {
    direct(v, w);               // w = K^-1 v
    const double vw = v * w, ww = w * w;
    if (!(ww > 0) || !(vw > 0)) break;
    lambda = vw / ww;           // Rayleigh quotient of w: w^T K w / w^T w = w^T v / w^T w
    w /= std::sqrt(ww);
    v = w;
  }
  return std::isfinite(lambda) && lambda > 0 ? K.linfty_norm() / lambda : NAN;
}

template <class Solve>
void solve_and_refine(const SparseMatrix<double>& K, const Vector<double>& f, Vector<double>& x,
                      const Solve& direct, const std::string& name, double& eta,
                      double& change) {
  direct(f, x);
  Vector<double> r(f.size()), dx(f.size());
  K.vmult(r, x);
  r.sadd(-1.0, 1.0, f);  // r = f - K x
  direct(r, dx);
  x += dx;
  K.vmult(r, x);
  r.sadd(-1.0, 1.0, f);
  const double xn = x.linfty_norm(), denom = K.linfty_norm() * xn + f.linfty_norm();
  eta = denom > 0 ? r.linfty_norm() / denom : (r.linfty_norm() > 0 ? INFINITY : 0.0);
  change = xn > 0 ? dx.linfty_norm() / xn : 0.0;
  if (!std::isfinite(xn)) eta = INFINITY;
  if (!(eta <= kBackwardErrorLimit)) {
    std::ostringstream s;
    s << "FEM: " << name << " solve left a backward error |f - K x| / (|K| |x| + |f|) = " << eta
      << " after one refinement step (refused above " << kBackwardErrorLimit
      << ", a million round-offs)";
    throw SolverError(s.str());
  }
}

}  // namespace

// -------------------------------------------------------------------------------------------
// Serial.

Solver::Impl::DirectSolve Solver::Impl::solve_direct(SerialSystem& sys) {
  const SparseMatrix<double>& K = sys.K;
  const Vector<double>& rhs = sys.rhs;
  Vector<double>& u = sys.u;
  DirectSolve out;
  if (opt.direct_solver == "umfpack") {
    SparseDirectUMFPACK direct;
    try {
      direct.initialize(K);
    } catch (const std::exception& e) {
      throw SolverError(std::string("FEM: UMFPACK factorisation failed: ") + e.what());
    }
    solve_and_refine(
        K, rhs, u, [&](const Vector<double>& b, Vector<double>& x) { direct.vmult(x, b); },
        "UMFPACK (sparse LU)", out.backward_error, out.refinement_change);
    out.condition_estimate = condition_estimate(
        K, u, [&](const Vector<double>& b, Vector<double>& x) { direct.vmult(x, b); });
  } else {
    const Geometry& g = scene.geometry;
    const double aspect = std::max(g.width, g.height) / std::min(g.width, g.height);
    std::ostringstream hint;
    hint << "the body is " << aspect << " times longer than deep, and the stiffness's "
         << "condition number grows with the square of that and of the level's cells across "
         << "the depth (a lower fem.refinements, or a shorter body, helps)";
    const CholmodFactor chol(K, hint.str());
    const auto solve = [&](const Vector<double>& b, Vector<double>& x) { chol.solve(b, x); };
    solve_and_refine(K, rhs, u, solve, "CHOLMOD (supernodal Cholesky)", out.backward_error,
                     out.refinement_change);
    out.condition_estimate = condition_estimate(K, u, solve);
  }
  return out;
}

// -------------------------------------------------------------------------------------------
// MPI.

unsigned Solver::Impl::solve_cg_amg(const DoFHandler<dim>& dh, DistributedSystem& sys) {
  const TrilinosWrappers::SparseMatrix& K = sys.K;
  const TrilinosWrappers::MPI::Vector& rhs = sys.rhs;
  TrilinosWrappers::MPI::Vector& u = sys.u;
  TrilinosWrappers::PreconditionAMG amg;
  TrilinosWrappers::PreconditionAMG::AdditionalData data;
  data.elliptic = true;
  data.higher_order_elements = fe.degree > 1;
  data.smoother_sweeps = 2;
  data.aggregation_threshold = 0.02;
  std::vector<std::vector<bool>> modes;
  DoFTools::extract_constant_modes(dh, ComponentMask(), modes);
  data.constant_modes = modes;
  amg.initialize(K, data);
  // Tight enough that 2 ranks reproduce the serial direct solve to 1e-8 relative. deal.II's
  // CG (AztecOO's gives up with "loss of precision" near round-off).
  SolverControl control(20000, 1e-13 * rhs.l2_norm());
  SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
  try {
    cg.solve(K, u, rhs, amg);
  } catch (const SolverControl::NoConvergence& e) {
    std::ostringstream s;
    s << "FEM: CG + AMG did not converge in " << e.last_step
      << " iterations: relative residual " << e.last_residual / rhs.l2_norm()
      << " (asked 1e-13)";
    throw SolverError(s.str());
  } catch (const std::exception& e) {
    throw SolverError(std::string("FEM: CG + AMG failed: ") + e.what());
  }
  return control.last_step();
}

}  // namespace bbm::fem

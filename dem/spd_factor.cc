#include "dem/spd_factor.h"

#include <dlfcn.h>

#include <Eigen/CholmodSupport>
#include <mutex>
#include <omp.h>

#include "cases/errors.h"

namespace bbm::dem {

namespace {

// OpenBLAS's threaded builds take their thread count from the environment or the cores; one
// thread keeps every sum in one order (a no-op with the serial OpenBLAS or the reference BLAS,
// which have no such symbol or ignore it).
void pin_blas_to_one_thread() {
  static std::once_flag once;
  std::call_once(once, [] {
    using SetThreads = void (*)(int);
    if (auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
      f(1);
  });
}

}  // namespace

struct SpdFactor::Impl {
  Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
};

SpdFactor::SpdFactor(const Eigen::SparseMatrix<double>& lower, const std::string& what)
    : impl_(std::make_unique<Impl>()) {
  pin_blas_to_one_thread();
  // Supernodal LL^T from kSupernodalFromRows rows; below, simplicial LL^T, which does not pay
  // the supernodes' BLAS calls and parallel-region set-ups on small problems. LL^T in both, so a
  // stiffness that is not positive definite fails the factorisation (LDL^T would pass it).
  impl_->llt.setMode(lower.rows() >= kSupernodalFromRows ? Eigen::CholmodSupernodalLLt
                                                         : Eigen::CholmodSimplicialLLt);
  // CHOLMOD's default ordering: AMD, and METIS as well when AMD's fill is large (the better of
  // the two is kept); both are deterministic.
  //
  // CHOLMOD 3 (SuiteSparse 5) opens its supernodal loops with num_threads(4), a constant of
  // its build: on two cores that is four threads contending for each supernode's copies. A
  // host teams region with thread_limit(1) caps every parallel region inside it at one thread
  // (OpenMP 5.0, 2.7: thread-limit-var), so the factorisation runs on the calling thread
  // (BM_SolveOnlyFixedBeam/25: 0.77 of the wall time, BM_StaticSolveOldNew/80/1: 0.68; the same
  // bits on every shipped case: those loops copy and assemble, they do not reduce). A teams
  // construct may not be nested in a parallel region, so there the call goes as it is.
  if (omp_in_parallel()) {
    impl_->llt.compute(lower);
  } else {
#pragma omp teams num_teams(1) thread_limit(1)
    impl_->llt.compute(lower);
  }
  if (impl_->llt.info() != Eigen::Success)
    throw SolverError(what + " (" + spd_factor_name() +
                      "): the factorisation of the stiffness failed (not positive definite: a "
                      "mechanism the checks did not catch)");
}

SpdFactor::~SpdFactor() = default;

Eigen::VectorXd SpdFactor::solve(const Eigen::VectorXd& b) const { return impl_->llt.solve(b); }

Eigen::Index SpdFactor::rows() const { return impl_->llt.rows(); }

double SpdFactor::flops() const { return impl_->llt.cholmod().fl; }

double SpdFactor::factor_nonzeros() const { return impl_->llt.cholmod().lnz; }

int SpdFactor::ordering() const {
  const cholmod_common& c = impl_->llt.cholmod();
  return c.selected >= 0 && c.selected < CHOLMOD_MAXMETHODS + 1 ? c.method[c.selected].ordering
                                                                : -1;
}

const char* spd_factor_name() { return "CHOLMOD LL^T"; }

}  // namespace bbm::dem

// The sparse Cholesky factorisation of the DEM's stiffness (static solve, shift-invert of the
// spectrum): CHOLMOD's LL^T (through Eigen's CholmodDecomposition), supernodal as the FEM's
// serial solve from kSupernodalFromRows rows, simplicial below.
//
// Why not Eigen's SimplicialLDLT (used before): on the fixed beam it grew as N^1.40 from 19k to
// 308k particles (fill-reducing AMD, column-by-column elimination); the supernodal factorisation
// does the same elimination in dense blocks through the BLAS (README, "Performance").
//
// Determinism (DEVELOPERS.md): the factor is bitwise the same on any --threads. CHOLMOD 3
// (SuiteSparse 5) runs single-threaded but for the BLAS; the suite ships OpenBLAS's serial
// variant (.ci/debian-packages.txt) and, should another OpenBLAS be the system BLAS, this pins it
// to one thread before the first factorisation (a threaded dgemm may split sums differently).
#pragma once

#include <Eigen/Sparse>
#include <memory>
#include <string>

namespace bbm::dem {

class SpdFactor {
 public:
  // Factorise the symmetric matrix given by its lower triangle (column-major). `what` names the
  // solve in the SolverError thrown when the matrix is not positive definite.
  SpdFactor(const Eigen::SparseMatrix<double>& lower, const std::string& what);
  ~SpdFactor();
  SpdFactor(const SpdFactor&) = delete;
  SpdFactor& operator=(const SpdFactor&) = delete;
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  Eigen::Index rows() const;
  // CHOLMOD's own count of the factorisation: floating-point operations and nonzeros in L
  // (cholmod_common fl and lnz), for the growth the static solve can have at all (README,
  // "Performance": a 2D lattice's factor costs O(N^1.5) flops under any ordering).
  double flops() const;
  double factor_nonzeros() const;
  int ordering() const;  // the ordering CHOLMOD kept (CHOLMOD_AMD, CHOLMOD_METIS, ...)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// From this many rows the factorisation is supernodal, below it simplicial (spd_factor.cc).
// BM_SolveOnlyFixedBeam (wall, one process each), simplicial against supernodal: 3.7 / 11.9 ms
// at 3 813 rows, 24.1 / 49.7 ms at 14 823, 158 / 156 ms at 58 443, 1.16 / 0.76 s at 232 083.
constexpr int kSupernodalFromRows = 50000;

// Name of the factorisation, for messages: "CHOLMOD LL^T".
const char* spd_factor_name();

}  // namespace bbm::dem

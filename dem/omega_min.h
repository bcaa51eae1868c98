// The lowest natural frequency of the supported model without factorising its stiffness
// (issue 27): LOBPCG on K x = omega^2 M x, preconditioned by a two-level method whose coarse
// space is the rigid motion of geometric aggregates of particles (dem/README.md, "omega_min
// without a factorisation").
//
// What it returns and how far it is trusted:
//  * omega_upper = sqrt(x^T K x / x^T M x) of the final iterate: a Rayleigh quotient, so a
//    proven upper bound of omega_min (Courant-Fischer), whatever the iteration did.
//  * omega_lower: sqrt(theta - 10 e), e the remaining error of theta = omega_upper^2 read from
//    the iteration's own rate (e = dtheta q / (1 - q), q the larger of the last two ratios of
//    successive decreases; the factor 10 is a margin, omega_min.cc says why that size). An
//    estimate, not a proof: tested against dense eigensolves (tests/test_spectrum.cc) and the
//    factorisation's Lanczos value on every shipped scene (tests/test_omega_min.cc).
// The explicit run takes omega_lower for its damping and its error bars: damping chosen from an
// omega_min below the truth costs steps linearly in the error, one above it as its square root
// (dem/README.md derives both), and the error bars |e|_M <= |M^-1/2 r| / omega_min^2 only grow.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "dem/explicit.h"
#include "dem/model.h"

namespace bbm::dem {

struct OmegaMinEstimate {
  double omega_upper = 0.0;  // Rayleigh quotient of the last iterate: >= omega_min
  double omega_lower = 0.0;  // the estimate's lower end (above)
  double theta_error = 0.0;  // e: the estimated error of theta = omega_upper^2 [1/s^2]
  int iterations = 0;        // LOBPCG iterations (3 stiffness products each)
  int coarse_rows = 0;       // size of the aggregates' rigid-motion space
  bool converged = false;    // the estimate met `tol` within the iteration budget
  double coarse_s = 0.0, iterate_s = 0.0;
};

// The 3 x 3 diagonal block of K at every particle (its bonds and anchors, all DOFs): the
// two-level smoother's and the omega_max bound's, computed once for both.
std::vector<Eigen::Matrix3d> diagonal_blocks(const BondKernel& kernel, int particles);

// The omega_max bound of dem/explicit.h (Collatz-Wielandt on |M^-1/2 K M^-1/2|, `iterations`
// power steps after Gershgorin's row sum) without assembling K: the same matrix B applied bond
// by bond. inv_mass as below.
double omega_max_bound(const BondKernel& kernel, const std::vector<Eigen::Matrix3d>& blocks,
                       const Eigen::VectorXd& inv_mass, int iterations);

// inv_mass: 1/m per DOF of the model (0 for held DOFs), as explicit_system builds it. `tol`:
// stop when theta_error <= tol * theta (the interval [omega_lower, omega_upper] is then at most
// 5 tol wide, relative). Not converged within 200 iterations: `converged` false. `threads`
// is handed to the bond kernel, whose products are bitwise the same on any thread count, so the
// estimate is too.
OmegaMinEstimate omega_min_two_level(const Model& m, const BondKernel& kernel,
                                     const std::vector<Eigen::Matrix3d>& blocks,
                                     const Eigen::VectorXd& inv_mass, double tol, int threads);

}  // namespace bbm::dem

// The static solve by preconditioned conjugate gradients with a smoothed-aggregation algebraic
// multigrid preconditioner (dem.static_solver = "amg"): O(N) work per iteration and, on the beam
// lattices, an iteration count that does not grow with N, against the direct factor's O(N^1.5)
// flops (the 2-D elimination bound of any ordering; README, "Performance").
//
// The preconditioner is Trilinos ML in its own shared library, libbbm_dem_amg.so (dem/amg_ml.cc,
// dem/amg_api.h), dlopen()ed by the first solve that asks for it: the direct solve and every
// DEM-only command on a scene without the option load neither Trilinos nor MPI.
//
// Stop rule and error bar (dem/README.md, "The iterative static solve", has the derivation).
// PCG from x0 = 0 with rho_k = r_k^T M^-1 r_k and mu_min the smallest eigenvalue of M^-1 K:
//   ||x - x_k||_K^2 = r_k^T K^-1 r_k <= rho_k / mu_min,   ||x||_K^2 >= b^T x_k,
// so eps_k = sqrt(rho_k / (mu_min b^T x_k)) bounds the relative energy-norm error; mu_min is the
// smallest Ritz value of the Lanczos tridiagonal CG builds from its own coefficients (converged
// to it from above, so eps_k is an estimate, not a bound). The iteration stops at eps_k <= 1e-10.
// The displacements' error bar (the translations, max norm, relative to the largest one) is the
// largest of eps_k, the translations' change over the last two iterations scaled by the energy
// error's reduction over them, |x_k - x_{k-2}|_inf / |x_k|_inf * q / (1 - q), q = eps_k /
// eps_{k-2} (the tail of a linearly converging iteration, the iterative analogue of the direct
// solve's refinement change), and the bound at the largest translation through its point
// compliance. The rotations get the same change estimate, not claimed as a bound; forces and
// stresses are bounded through ||x - x_k||_K <= sqrt(rho_k / mu_min) instead (dem/force_bounds.h).
#pragma once

#include "dem/model.h"

namespace bbm::dem {

constexpr double kAmgEnergyTolerance = 1e-10;  // on eps_k: the direct solve's bar at 308k
                                               // particles (9.9e-11, README "Performance")
constexpr int kAmgMaxIterations = 500;         // 15 are needed at 19k to 1M particles
// dem.static_solver = "auto" takes this solve from this many particles on, the direct one below:
// where the whole process breaks even on the fixed beam (README, "Performance": `bbm run --only
// dem`, the AMG run 1.38 of the direct one at 308k particles and 0.68 at 1M, paired; about 530k
// interpolated in log-log). The AMG's fixed costs (its library's load, MPI's start, the force
// bars' window pass) are what the direct solve saves on the smaller lattices.
constexpr int kAutoAmgParticles = 500000;
// What "auto" resolves to: amg from kAutoAmgParticles on without ties (the iterative solve takes
// none), direct otherwise; direct and amg as asked.
inline DemStaticSolver resolve_static_solver(DemStaticSolver asked, int particles, bool ties) {
  if (asked != DemStaticSolver::automatic) return asked;
  return particles >= kAutoAmgParticles && !ties ? DemStaticSolver::amg : DemStaticSolver::direct;
}

// K u = f with the held DOFs eliminated (kept as rows of the diagonal, right-hand side 0, so
// every particle keeps its 3 DOFs for the multigrid's blocks). Throws SolverError when the
// library cannot be loaded, the hierarchy cannot be built, or the iteration breaks down or does
// not converge; MechanismError for tied DOFs (the scene loader refuses those first).
// `tolerance` is the stop rule's bound on eps_k (tests try looser ones, to see the error bar hold
// where the error is far above round-off).
Eigen::VectorXd solve_static_amg(const Model& m, StaticSolveInfo* info,
                                 double tolerance = kAmgEnergyTolerance);

// Whether this process has loaded libbbm_dem_amg.so.
bool amg_loaded();

}  // namespace bbm::dem

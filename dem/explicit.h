// Explicit DEM dynamics with Rayleigh damping, run to the static state (paper eqs. (1)-(5)).
//
// Two schemes, for M a + C v + K u = f with lumped M (disc mass rho pi r^2 b, rotational
// inertia m r^2 / 2) and C = alpha M + beta K:
//
//  * central_difference (velocity Verlet, damping on the half-step velocity):
//        v+ = v + dt/2 a,   u' = u + dt v+,   a' = M^-1 (f - K (u' + beta v+)) - alpha v+,
//        v' = v+ + dt/2 a'.
//    Single-DOF amplification (x, dt v) with W = omega dt, zeta = alpha/(2 omega) + beta omega/2:
//        A = [[1 - W^2, 1 - 2 zeta W], [-W^2, 1 - 2 zeta W]],  tr A = 2 - W^2 - 2 zeta W,
//        det A = 1 - 2 zeta W.
//    Jury's conditions give stability iff W <= 2 (sqrt(1 + zeta^2) - zeta): the familiar
//    2 / omega_max at zero damping, lowered by damping of the highest mode.
//
//  * printed_eq2_4 (eqs. (2)-(4) exactly as printed: v' = v + dt a, u' = u + dt v + dt^2/2 a,
//    a' from the forces at (u', v')):
//        A = [[1 - W^2/2, 1 - zeta W], [-W^2, 1 - 2 zeta W]],  tr A = 2 - W^2/2 - 2 zeta W,
//        det A = 1 - 2 zeta W + W^2 / 2.
//    Undamped, det A = 1 + W^2/2 > 1 for every dt: the printed scheme is unconditionally
//    unstable without damping (its velocity update is forward Euler). With damping it is
//    stable iff W <= 4 zeta and zeta W <= 1 in *every* mode: the damping must grow with the
//    frequency, so mass-proportional damping alone forces dt <= 2 alpha / omega_max^2.
//    Stiffness-proportional damping beta = 1 / omega_max makes it stable up to about
//    2 / omega_max, at the price of strongly damping the highest modes.
//    (The printed eq. (4) also has a = -F/m; with F the sum of forces acting on the particle,
//    eq. (5), the sign must be +, which is what we implement.)
#pragma once

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <functional>
#include <string>
#include <vector>

#include "dem/model.h"

namespace bbm::dem {

enum class Integrator { central_difference, printed_eq2_4 };
const char* integrator_name(Integrator s);

struct Damping {
  double alpha = 0.0;  // mass-proportional [1/s]
  double beta = 0.0;   // stiffness-proportional [s]
  double zeta(double omega) const { return alpha / (2.0 * omega) + beta * omega / 2.0; }
};

// Largest stable omega dt of one mode with damping ratio zeta (closed forms above).
double critical_omega_dt(Integrator s, double zeta);
// Largest stable dt over all modes with omega in [omega_min, omega_max] (the bound of each mode
// evaluated on a fine logarithmic grid and at both ends; for Rayleigh damping it is monotone
// in omega, so the ends decide, the grid is a guard).
double critical_dt(Integrator s, const Damping& d, double omega_min, double omega_max);

// Spectral radius of the amplification matrix A of one mode (closed form of the 2 x 2 matrix).
double amplification_radius(Integrator s, double omega_dt, double zeta);

// Per-bond constants for the explicit kernel (structure of arrays, precomputed once).
//
// Parallel without races, deterministic whatever the thread count: the body is cut into
// `bands` slabs across its longer axis, each at least one bond long, so a bond joins particles
// of one slab (an internal bond) or of two neighbouring slabs (an interface bond). A pass does
// the internal bonds of all slabs in parallel, then the interfaces between slabs 2k and 2k+1,
// then those between 2k+1 and 2k+2; no two tasks of a phase touch the same particle. The number
// of slabs is fixed by the geometry, not by the threads, so every particle sums its bond
// forces in the same order on 1 or N threads: results are bitwise identical.
struct BondKernel {
  std::vector<int32_t> i, j;
  std::vector<double> c, s, a, k12, k6, k4, k2;  // cos, sin, EA/l, 12EI/l^3, 6EI/l^2, 4EI/l, 2EI/l
  int bands = 1;
  // Bonds of slab g: [group_start[g], group_start[g + 1]) for g < bands; the interface between
  // slabs k and k + 1 is group bands + k.
  std::vector<int> group_start;
  std::vector<int> band_dof_start;  // DOFs of the particles of slab g (for zeroing f)
  std::vector<int32_t> band_dofs;
  int dofs = 0;
  // The model's anchors (bonds to held wall points, dem/model.h): particle, 3 x 3 row-major.
  std::vector<int32_t> anchor_particle;
  std::vector<std::array<double, 9>> anchor_K;
  static BondKernel build(const Model& m);
  int size() const { return static_cast<int>(i.size()); }
  // f = K w over all DOFs (f is overwritten). `threads` <= 0: OpenMP default.
  void apply(const double* w, double* f, int threads = 1) const;
  void apply_anchors(const double* w, double* f) const;  // f += K_anchor w
};

// What the explicit loop needs from the model; independent of particles so a single-DOF test
// can drive the same integrator.
struct ExplicitSystem {
  int dofs = 0;
  std::function<void(const double* w, double* f)> stiffness_times;  // f = K w
  Eigen::VectorXd inv_mass;  // 1/m per DOF (0 for held DOFs)
  Eigen::VectorXd f_ext;
  Eigen::VectorXd residual_weight;  // weights of the residual norm (1 for forces, 1/r moments)
  // The kernel's slabs as DOF lists (BondKernel::band_dof_start, band_dofs; empty: none). On
  // more than one thread the integrator's vector passes walk the DOFs slab by slab with the
  // kernel's static schedule, so each thread updates the u, v and f its kernel phase touched
  // and the cache lines stay with their core (split by index instead, each step moved them
  // between the cores: a 231k-bond step took 1.21 ms on 2 threads against 1.62 ms on one while
  // its kernel alone went from 1.24 to 0.65 ms). Elementwise passes: results are unchanged.
  std::vector<int> part_start;
  std::vector<int32_t> part_dofs;
};

struct ExplicitOptions {
  Integrator scheme = Integrator::central_difference;
  double dt = 0.0;
  Damping damping;
  double residual_tol = 1e-6;
  long max_steps = 1000000;
  int check_every = 10;  // residual check interval (steps)
  // Unstable when the relative residual exceeds this many times its start value (a stable
  // damped run from rest stays near or below 1; an unstable one grows geometrically).
  double blowup_factor = 1e4;
  // Slow growth (dem/README.md, "Instability"): the largest residual of consecutive windows of
  // this many steps; two windows in a row that grow, ending above twice the smallest window
  // maximum so far, mean a growing mode. 0: off. run_explicit uses half the longest natural
  // period, pi / (omega_min dt), so that every mode's |residual| peaks inside each window.
  long growth_window = 0;
  int threads = 1;
  // Called every `check_every` steps with (step, relative residual); may print progress.
  std::function<void(long, double)> on_check;
  // Called every `frame_every` steps (0: never) with the state, for VTK frames.
  long frame_every = 0;
  std::function<void(long, const Eigen::VectorXd& u, const Eigen::VectorXd& v)> on_frame;
  // For error messages: dt / dt_crit as the caller computed it.
  double dt_over_crit = 0.0;
};

enum class Outcome { converged, max_steps, unstable };
const char* outcome_name(Outcome o);

struct ExplicitStats {
  long steps = 0;
  double residual = 0.0;  // final relative residual |f - K u| / |f| (weighted)
  bool converged = false;
  Outcome outcome = Outcome::max_steps;
  std::string failure;  // unstable: what was seen, at which step, with dt and the damping
  std::vector<std::pair<long, double>> history;  // (step, relative residual)
  double wall_s = 0.0;
};

// Integrate from (u, v) until the relative residual is below tol (Outcome::converged), or
// max_steps (Outcome::max_steps), or an instability is seen (Outcome::unstable, `failure` says
// which: a non-finite state, a residual beyond blowup_factor, or slow growth over
// growth_window). It does not throw for these: the caller reports the run and fails it (exit 3).
// Throws SolverError only for a dt that is not a positive number or a system without load.
ExplicitStats integrate(const ExplicitSystem& sys, const ExplicitOptions& o, Eigen::VectorXd& u,
                        Eigen::VectorXd& v);

// The model as an ExplicitSystem (lumped masses, matrix-free bond kernel).
ExplicitSystem explicit_system(const Model& m, const BondKernel& kernel, int threads);

// Extreme natural frequencies of the supported model (free DOFs). omega_max: a proven upper
// bound, sqrt of min over d of max_i (|A| d)_i / d_i (Collatz-Wielandt; d = 1 is Gershgorin's
// row sum, then power-iteration steps on |A|) for A = M^-1/2 K M^-1/2, so dt below 2 / omega_max
// is stable for every mode (dem/README.md, "Time step"). omega_min (dem/README.md, "omega_min
// without a factorisation"): by default LOBPCG with a two-level preconditioner (dem/omega_min.h),
// omega_min the lower end of its estimate and omega_min_upper its Rayleigh quotient (a proven
// upper bound); `factorisation`: Lanczos on the inverse operator (shift-invert at 0, with
// CHOLMOD's supernodal factor of K) to 1e-6, the exact path the tests compare with, and the
// fallback when the two-level iteration does not converge within its budget.
enum class OmegaMinMethod { two_level, factorisation };
struct Spectrum {
  double omega_min = 0.0, omega_max = 0.0;
  std::string omega_max_method;
  std::string omega_min_method;   // "lobpcg two-level" or "shift-invert lanczos (cholmod)"
  double omega_min_upper = 0.0;   // a proven upper bound of omega_min (the Rayleigh quotient)
  double omega_min_error = 0.0;   // (omega_min_upper - omega_min) / omega_min: the estimate's width
  int omega_min_iterations = 0;   // LOBPCG iterations (two-level) or 0
  double wall_s = 0.0, omega_max_s = 0.0, omega_min_s = 0.0;
};
Spectrum estimate_spectrum(const Model& m);
// The omega_max bound above for K (lower triangle over the free DOFs) and M^-1/2 per free DOF,
// with `iterations` power steps after Gershgorin's row sum.
double omega_max_bound(const Eigen::SparseMatrix<double>& K_lower,
                       const Eigen::VectorXd& inv_sqrt_m, int iterations);
// Reuse a built kernel; `threads` for its products (bitwise the same result on any count).
Spectrum estimate_spectrum(const Model& m, const BondKernel& kernel,
                           OmegaMinMethod method = OmegaMinMethod::two_level, int threads = 1);
// omega_max itself (Lanczos to 1e-10 relative: a Ritz value, from below, not a bound): where
// the true spectrum is the prediction, as for the stability boundary of the failure study
// (compare/studies/failure_stability.cc); the solver's steps use the bound.
double omega_max_ritz(const Model& m, const BondKernel& kernel);

// Steps the spectrum allows: the optimal rate of a two-step stationary iteration (heavy ball
// with optimal step and momentum) is rho = (omega_max - omega_min) / (omega_max + omega_min)
// per step, so a residual reduction by tol takes ln(tol) / ln(rho) steps.
double optimal_steps(double omega_min, double omega_max, double tol);

// Largest amplification radius over omega in [omega_min, omega_max] (the grid of critical_dt)
// at this dt: above 1 the linear iteration has a growing mode, whatever the run shows.
double predicted_radius(Integrator s, const Damping& d, double dt, double omega_min,
                        double omega_max);

struct ExplicitRun {
  Model model;
  Result result;
  ExplicitStats stats;
  Spectrum spectrum;
  Damping damping;
  Integrator scheme = Integrator::central_difference;
  double dt = 0.0, dt_crit = 0.0;
  double optimal_steps = 0.0;     // ln(tol) / ln(rho) of the heavy-ball optimum (not a limit)
  double setup_s = 0.0;  // wall seconds before the first step: model, kernel, spectrum, options
  double predicted_radius = 0.0;  // > 1: the chosen dt and damping have a growing mode
  // Error bound of the final displacement against the static solution u* of the same model
  // (dem/README.md): |u - u*|_M <= |M^-1/2 r| / omega_min^2, and per DOF
  // |u_d - u*_d| <= |u - u*|_M / sqrt(m_d). Translation: the largest over translational DOFs.
  double error_m_norm = NAN;          // bound on |u - u*|_M [sqrt(kg) m]
  double translation_error = NAN;     // bound on any |u_x - u*_x|, |u_y - u*_y| [m]
  // |u - u*|_K <= |M^-1/2 r| / omega_min [J^1/2] (r^T K^-1 r with the same S), the bound the
  // force and stress bars derive from (dem/force_bounds.h).
  double energy_error = NAN;
  Eigen::VectorXd velocity;
  bool failed() const { return stats.outcome != Outcome::converged; }
  // One line: case, outcome, residual reached, steps, what to change (empty when converged).
  std::string failure_message(const std::string& case_name, double residual_tol,
                              long max_steps) const;
};

// Default damping: alpha = 2 omega_min omega_max / (omega_min + omega_max) (about twice the
// lowest frequency: critical damping of the lowest mode, the heavy-ball optimum), beta = 0 for
// central differences; the printed scheme also gets beta = 1 / omega_max, without which it has
// no useful stable step.
Damping default_damping(Integrator s, const Spectrum& sp);
// The scene's damping: dem.alpha (or dem.damping_ratio, alpha = 2 zeta omega_min) and dem.beta
// where given, the defaults above otherwise.
Damping scene_damping(const Scene& scene, Integrator s, const Spectrum& sp);

// Build the model, estimate its spectrum, choose damping (scene_damping) and dt (dem.dt, or
// dt_factor * dt_crit), and integrate from rest; the run's outcome is in stats (no throw for an
// unconverged or unstable run). `tune` may adjust the options (callbacks, frames) before the run; it gets
// the model, which lives in the returned ExplicitRun.
// `omega_min`: how the spectrum finds the lowest frequency (the factorisation only for tests).
ExplicitRun run_explicit(
    const Scene& scene, double lambda, Integrator scheme, int threads = 1,
    const std::function<void(ExplicitOptions&, const Model&)>& tune = nullptr,
    OmegaMinMethod omega_min = OmegaMinMethod::two_level);

}  // namespace bbm::dem

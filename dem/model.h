// DEM-BBM model: particles, beam bonds with their per-bond constants, supports and loads, and
// the static solve with its post-processing (bond forces, eqs. (7)(8); particle stress, eq. (10)).
//
// DOFs: particle k owns global DOFs 3k (u_x), 3k+1 (u_y), 3k+2 (rotation, counter-clockwise).
#pragma once

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <map>
#include <string>
#include <vector>

#include "cases/scene.h"
#include "dem/packing.h"
#include "dem/stress.h"

namespace bbm::dem {

// Per-bond constants, precomputed once (structure of arrays).
struct Bonds {
  std::vector<int32_t> i, j;
  std::vector<double> l, c, s;  // length, direction cosines (from i to j)
  std::vector<double> A, I, h;  // section (eq. (6) row)
  std::vector<double> si, sj;   // distance from centre i (j) to the contact point on the bond
  int size() const { return static_cast<int>(i.size()); }
};

// One nodal load of f_ext and the boundary point it stands for (the centroid of its tributary
// segment on the loaded edge, or of its overlap with a patch), where the consistent stress
// applies it (dem/stress.h).
struct PointLoad {
  int particle = 0;
  double fx = 0.0, fy = 0.0;
  double x = 0.0, y = 0.0;
};

// A DOF that moves with another: u[slave] = c u[master] (the particles on a rotating bearing
// plate, dem/supports.h). Only the static solve takes ties.
struct Tie {
  int slave = 0, master = 0;
  double c = 0.0;
};

// A bond from a particle to a point of a supported wall (dem/README.md, "The clamp at the
// wall"): the hexagonal packing's odd-row end disc, a radius inside a vertical edge, to the
// wall point at its height. It is the half of the row bond to the disc's mirror image that lies
// in the body: length r, the row bond's section (times the section policy's edge-row weight).
// The wall point holds what the edge's support holds; its free DOFs are condensed out, so the
// anchor is a 3 x 3 stiffness on the particle's DOFs. Its force on the particle acts at the
// wall point (eq. (10) and the consistent stress count it as a bond whose contact is there).
struct Anchor {
  int particle = 0;
  double x = 0.0, y = 0.0;             // the wall point
  double A = 0.0, I = 0.0, h = 0.0;    // section
  std::array<bool, 3> held{};          // wall point DOFs held (u_x, u_y, rotation)
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();  // condensed stiffness, global axes
};

struct Model {
  Particles particles;
  Bonds bonds;
  double young = 0.0, thickness = 0.0, lambda = 0.0, density = 0.0;
  Material material;                 // strengths for the breakage flag
  std::vector<uint8_t> held;         // 3 per particle: 1 if the DOF is held by a support
  Eigen::VectorXd f_ext;             // 3 per particle: external nodal loads [N, N, N m]
  std::vector<Tie> ties;             // tied DOFs (never held); masters are free DOFs
  std::vector<Anchor> anchors;       // bonds to held wall points (scene.dem.wall_anchors)
  std::vector<PointLoad> loads;      // the loads f_ext is made of, with their points
  Geometry body;                     // the scene's rectangle
  std::array<SupportKind, 4> supports{};  // by edge
  Tiles tiles;                       // power cells of the particles (dem/stress.h)
  // scene.dem.static_solver, "auto" resolved by build_model to direct or amg
  DemStaticSolver static_solver = DemStaticSolver::direct;

  int dofs() const { return 3 * particles.size(); }
};

// Build the model of a scene for one lambda: packing, bonds, supports, loads (by tributary
// length along each edge). Throws InputError for bad geometry, MechanismError when the model
// cannot carry load (see check_mechanisms).
Model build_model(const Scene& scene, double lambda);

// Build from a given packing and bond list (for hand-made packings and tests).
Model build_model(Particles particles, const BondList& bonds, const Scene& scene, double lambda);

// Throw MechanismError if some particle has no bond, some bonded cluster has no support, or the
// supports of a cluster leave one of its rigid-body modes free. A connected frame with rigid
// joints has no internal mechanism, so these are all the ways K can be singular.
void check_mechanisms(const Model& m);

// Assemble the global stiffness (all DOFs, including held ones).
Eigen::SparseMatrix<double> assemble_stiffness(const Model& m);

// The lower triangle of K restricted to the DOFs with reduced[d] >= 0 (numbered 0..nf-1 in DOF
// order), assembled in place in compressed columns.
Eigen::SparseMatrix<double> assemble_free_lower(const Model& m, const std::vector<int>& reduced,
                                                int nf);

// Internal (elastic) nodal forces K u, computed bond by bond without assembling K.
void internal_forces(const Model& m, const Eigen::VectorXd& u, Eigen::VectorXd& f);

struct BondState {
  // Per bond: normal force N (tension > 0), shear V, end moments M_i, M_j (counter-clockwise,
  // acting on the bond), and the stresses of eqs. (7)(8).
  std::vector<double> N, V, Mi, Mj, sigma_max, sigma_min, tau;
  std::vector<uint8_t> broken;  // stress beyond an allowable value of the scene's material
};

struct ParticleStress {  // full 2x2 tensor sigma_ab = (1/V_p) sum s_a F_b
  std::vector<double> xx, xy, yx, yy;
  double txy(int k) const { return 0.5 * (xy[k] + yx[k]); }
};

struct Result {
  Eigen::VectorXd u;  // 3 per particle
  BondState bonds;
  ParticleStress stress;      // eq. (10) as printed: bond forces only, over pi r^2 b
  ParticleStress consistent;  // every force on the particle, over its tile (dem/stress.h)
  std::map<std::string, double> metrics;
  double wall_s = 0.0;
  int particles = 0, bond_count = 0;
};

// Static equilibrium K u = f with supports eliminated (CHOLMOD supernodal LL^T, dem/spd_factor.h,
// or, for m.static_solver = amg, PCG with a multigrid preconditioner, dem/static_amg.h); with ties, of
// T^T K T x = T^T f, u = T x, where T maps the free DOFs to all (a slave is c times its master).
// What the solve leaves to judge it by (the solver-limits study, compare/studies/failure_solver.cc):
// the normwise backward error eta = |f - K x| / (|K| |x| + |f|) (infinity norms) after the
// refinement step, the relative change |dx| / |x| that step made (the forward error of the first
// solve, to first order), and, when asked, an estimate of cond(K) in the 2-norm: the Gershgorin
// bound on lambda_max over lambda_min from inverse iteration with the factor (from above, so the
// estimate is low by at most that iteration's error).
// The iterative solve (dem/static_amg.h) leaves refinement_change and condition_estimate NaN
// and says instead: its PCG iterations (and the point-compliance solve's), the multigrid's
// levels, the relative energy-norm error estimate eps_k, the error bar of the translations
// relative to the largest translation (max norm) and that of the rotations relative to the
// largest rotation, it stopped with; setup (assembly, hierarchy) and iteration seconds; and
// energy_norm_error, the absolute sqrt(rho_k / mu_min) >= ||u - u*||_K [J^1/2] the force and
// stress bars derive from (dem/force_bounds.h).
struct StaticSolveInfo {
  double backward_error = NAN, refinement_change = NAN, condition_estimate = NAN;
  int iterations = 0, dual_iterations = 0, levels = 0;
  double energy_error = NAN, iterative_error = NAN, rotation_error = NAN;
  double energy_norm_error = NAN;
  double setup_s = NAN, iterate_s = NAN;
};
Eigen::VectorXd solve_static(const Model& m, StaticSolveInfo* info = nullptr,
                             bool estimate_condition = false);

// Bond forces, stresses, breakage flags, particle stresses and metrics of a displacement field.
Result post_process(const Model& m, const Eigen::VectorXd& u);

// build_model + check + solve_static + post_process, timed.
Result run_static(const Scene& scene, double lambda);

}  // namespace bbm::dem

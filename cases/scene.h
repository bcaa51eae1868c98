// A scene: one structural problem that both solvers (DEM-BBM and the FEM reference) are asked
// to solve. Loaded from a TOML file (schema and units in cases/README.md), validated in full
// before any solver sees it, so a solver can trust every field.
//
// SI units throughout: metres, newtons, pascals, kilograms, seconds.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "errors.h"

namespace bbm {

enum class Edge { left = 0, right = 1, bottom = 2, top = 3 };
inline constexpr std::array<Edge, 4> kAllEdges{Edge::left, Edge::right, Edge::bottom, Edge::top};
const char* edge_name(Edge e);

// What a support holds on one edge. roller_x rolls along x (u_y held), roller_y rolls along y
// (u_x held); pinned holds both translations; fixed also holds the rotation (DEM) -- for the
// continuum the two are the same: a plane-elasticity edge has no rotational DOF.
enum class SupportKind { none, fixed, pinned, roller_x, roller_y };
const char* support_name(SupportKind s);

enum class Packing { square, square_centered, hexagonal };
const char* packing_name(Packing p);

enum class DemSolver { static_solve, explicit_dynamics };
const char* dem_solver_name(DemSolver s);

// The static solve's linear solver: direct (CHOLMOD supernodal LL^T) or PCG with a
// smoothed-aggregation multigrid preconditioner (dem/static_amg.h; loaded on demand).
enum class DemStaticSolver { direct, amg, automatic };  // "auto": by size (dem/static_amg.h)
const char* dem_static_solver_name(DemStaticSolver s);

// Explicit scheme: central differences (velocity Verlet) or eqs. (2)-(4) as printed.
enum class DemIntegrator { central_difference, printed };

struct Vec2 {
  double x = 0.0, y = 0.0;
};

struct Geometry {  // a rectangle [0, width] x [0, height], thickness out of plane
  double width = 0.0, height = 0.0, thickness = 0.0;
  double edge_length(Edge e) const {
    return (e == Edge::left || e == Edge::right) ? height : width;
  }
};

struct Material {
  double young = 0.0;    // E [Pa]
  double poisson = 0.0;  // nu [-]
  double density = 2500.0;  // rho [kg/m^3]; PAPER_NOTES: concrete, not given by the paper
  std::optional<double> tensile_strength;  // allowable bond sigma [Pa] (eq. 7)
  std::optional<double> compressive_strength;  // allowable |sigma_min| [Pa]
  std::optional<double> shear_strength;    // allowable bond tau [Pa] (eq. 8)
  // The FEM's plane-stress stiffness instead of E and nu, Voigt form with engineering shear,
  // (sigma_xx, sigma_yy, tau_xy) = C (eps_xx, eps_yy, gamma_xy), orthotropic in the x, y axes:
  // [C11, C12, C22, C66] [Pa]. Used by the FEM only (the DEM's bonds and calibration read E and
  // nu): to solve the continuum a lattice homogenises to (cases/README.md).
  std::optional<std::array<double, 4>> stiffness;
};

// A uniform load on one edge, stored as a line load [N/m]. A scene may give it as a total force
// [N]; that is the line load times the edge length, and `given_as_total` records which.
struct EdgeLoad {
  bool present = false;
  Vec2 line_load;
  bool given_as_total = false;
};

// A support on a point or on part of one edge ([[supports.bearing]], cases/README.md). Along an
// edge the coordinate s runs from the edge's start: x on bottom/top, y on left/right.
//  width = 0: a point support (the FEM vertex there; the DEM edge particle nearest to it).
//  width > 0: a rigid bearing plate over [at - width/2, at + width/2], bonded to the body. `fixed`
//  holds the plate still; `pinned` and the roller along the edge hinge it at its centre, so it
//  rotates with the body and its reaction passes through the centre (the statics of a beam on
//  it are those of a support at the centre).
struct Bearing {
  Edge edge = Edge::bottom;
  double at = 0.0;     // centre, along the edge [m]
  double width = 0.0;  // [m]; 0: a point
  SupportKind holds = SupportKind::pinned;
  bool point() const { return width == 0.0; }
  double lo() const { return at - 0.5 * width; }
  double hi() const { return at + 0.5 * width; }
};

// A uniform load on part of one edge ([[loads.patch]]): a loading plate of `width` centred at
// `at` (along the edge, as for Bearing), carrying `line_load` [N/m] over its width.
struct PatchLoad {
  Edge edge = Edge::top;
  double at = 0.0, width = 0.0;
  Vec2 line_load;
  bool given_as_total = false;
  double lo() const { return at - 0.5 * width; }
  double hi() const { return at + 0.5 * width; }
};

// How the bonds' two free parameters (lambda and the bond modulus) are chosen, always before
// the scene is solved and never from it (dem/README.md, "Calibration policies"):
//   paper    lambda as given (the column's lambda of the paper's Table 2), E_bond = E
//   column   lambda calibrated on the axial column at this packing and spacing, E_bond = E
//   lattice  (lambda, E_bond) from the homogenised lattice: E_x and nu (hexagonal) or E_x and G
//            (square packings) equal to the material's
//   section  lattice, plus the edge rows' bonds sized to the section's quadrature and the
//            clamped particles' rotations left free
enum class CalibrationPolicy { paper, column, lattice, section };
const char* calibration_name(CalibrationPolicy c);

struct DemSettings {
  Packing packing = Packing::square;
  CalibrationPolicy calibration = CalibrationPolicy::paper;
  // Resolved by dem::resolve_calibration before a solve (dem/policy.h); a scene may give
  // dem.bond_young under the paper policy. Unset: the bonds' modulus is material.young.
  std::optional<double> bond_young;
  // Edge bonds (section policy): the row bonds along an edge carry (1/2 - delta) of their
  // section, those one row inside (1 + delta); [0] the bottom and top edges, [1] the left and
  // right. NaN: the packing as built.
  std::array<double, 2> edge_delta{NAN, NAN};
  bool clamp_holds_rotation = true;  // a fixed edge holds its particles' rotations (DEM)
  // Hexagonal packing, supported vertical edges: an odd row's end disc (a radius inside the
  // edge) is bonded to a held point of the wall at x = 0 (or W) by half a row bond instead of
  // being held where it is (dem/README.md, "The clamp at the wall"). Set by the policies other
  // than paper.
  bool wall_anchors = false;
  std::string calibration_note;      // what the policy chose and from what (reports)
  std::string calibration_problem;   // a corrupt calibration cache entry met (re-calibrated)
  bool resolved = false;             // resolve_calibration has run
  double spacing = 0.0;  // centre distance of neighbouring equal discs (= 2 r) [m]
  std::vector<double> lambdas;  // bond height coefficient(s); lambdas[0] is "the" lambda
  DemSolver solver = DemSolver::static_solve;
  DemStaticSolver static_solver = DemStaticSolver::automatic;
  double bond_tolerance = 0.02;  // bond if distance <= (1 + tol) (r1 + r2)
  double small_radius = 0.4;     // square_centered: centre-disc radius / r (PAPER_NOTES)
  DemIntegrator integrator = DemIntegrator::central_difference;
  double dt_factor = 0.9;        // explicit: dt = dt_factor * dt_crit
  std::optional<double> dt;      // explicit: a time step [s] instead (may exceed dt_crit: a
                                 // stability study; the run's detector stops a growing one)
  // Explicit Rayleigh damping C = alpha M + beta K; unset: the spectral optimum
  // (dem/README.md). damping_ratio sets alpha = 2 zeta omega_min instead of alpha.
  std::optional<double> alpha, beta, damping_ratio;
  double residual_tol = 1e-6;    // explicit: stop when |out-of-balance| / |load| below this
  long max_steps = 2000000;      // explicit: step cap
  long max_particles = 2000000;  // budget: a packing larger than this is refused before it exists
  double lambda() const { return lambdas.front(); }
};

struct FemSettings {
  int degree = 2;
  // fem.degree = "auto": the study picks the degree that reaches fem.tolerance at least cost
  // (compare_case tries 1 to 4; `degree` holds 2 until then, for the budgets at load).
  bool degree_auto = false;
  // The level up to which the study waits for every metric of converge_on. Given in the scene
  // (refinements_given), it is also the finest level the study may use; left at its default,
  // the study goes on past it for the required metrics only (compare/requirements.h), until
  // they are certified or the DOF budget (max_dofs, max_memory_mib) or kMaxLevel stops it.
  int refinements = 5;
  bool refinements_given = false;
  static constexpr int kMaxLevel = 12;
  int first_level = 0;      // level the study starts at
  double tolerance = 1e-4;  // relative error estimate at which refinement stops
  bool plane_strain = false;
  bool adaptive = false;    // Kelly-adaptive refinement instead of uniform
  std::string solver = "cholmod";  // serial direct solver: cholmod or umfpack
  // Metrics whose verdict decides the stop; empty (the default): every compared metric.
  std::vector<std::string> converge_on;
  // Budget: no level beyond it is solved (refused if the first is). Sized for a 2-core machine:
  // a Q2 level of 1.5 M DOFs is about 10 s of CHOLMOD and 4 GiB there (cases/README.md).
  long max_dofs = 1500000;
  long memory_max_dofs = 0;  // derived at load: the most DOFs Scene::max_memory_mib allows
  long dof_budget() const {
    return memory_max_dofs > 0 ? std::min(max_dofs, memory_max_dofs) : max_dofs;
  }
  // DOFs of uniform level `level` (the base mesh has about square cells, one across the
  // shorter side of `g`).
  static double dofs_at(const struct Geometry& g, int degree, int level);
};

// Published values a case is checked against (Tables 1-3 of the paper).
struct PaperReference {
  std::string source;
  std::vector<double> lambdas;  // Table 1 rows
  std::vector<double> dy_mm;    // Table 1 deformation d_y [mm]
  std::optional<double> fit_a, fit_b, fit_r2, lambda_star;  // Table 2
  double tolerance = 0.0;  // relative tolerance on every Table 1 entry (0: not checked)
  std::map<std::string, double> fem, dem;  // Table 3 style: metric name -> value
};

// An accuracy gate: `on` says what is bounded.
//   ratio              DEM / FEM of `metric` (FEM taken the same way as the DEM, see compare/)
//   analytic_ratio     DEM / closed form
//   fem_analytic_ratio FEM / closed form
//   value              a comparison metric itself (for example field_l2_rel)
// Every gate is one of two kinds (cases/README.md, "Gates"):
//   derived     its bounds follow from exact statics, a closed form with its known model error,
//               a published number with its rounding, or a bound proven in dem/README.md;
//               `why` gives the derivation or the source
//   regression  a band around a value measured at commit `measured_at`: it catches a change,
//               it is not an accuracy claim
// A bound may be left open (min = -inf or max = +inf) when only one side is derived.
enum class GateKind { derived, regression };
struct Gate {
  std::string metric;
  std::string on = "ratio";
  double min = -INFINITY, max = INFINITY;
  std::string why;
  GateKind kind = GateKind::derived;
  std::string measured_at;  // regression: the commit the band was measured at
};

struct CompareSettings {
  double corner_exclusion = 0.1;  // particles this close to a singular corner (fraction of the
                                  // shorter side) are left out of the field errors
  bool run_fem = true;
  // The paired metrics compared and reported; empty: the default of the scene's kind
  // (compare::default_metrics).
  std::vector<std::string> metrics;
  // Metrics the scene requires certified (exact or converged) besides the default ones (the
  // compared displacements and section resultants, and what its gates bound): a required
  // value that is not makes the run exit 1 (compare/requirements.h).
  std::vector<std::string> require;
  // Deprecated (issue 25): compare.allow_unconverged is read, validated and otherwise ignored;
  // the run says so in a warning. The names are still checked against the compared metrics.
  bool allow_unconverged_given = false;
  std::vector<std::string> allow_unconverged_metrics;
};

// Closed-form reference a scene may name.
enum class AnalyticKind {
  none, axial, fixed_beam_uniform, cantilever_end_load,
  simply_supported  // a beam on two bearings of the bottom edge, vertical loads (beam_statics.h)
};

struct Scene {
  std::string file;  // where it was loaded from (for messages)
  std::string name;
  std::string description;
  // Scenes of one family differ only in the particle size (dem.spacing): verify compares them
  // for metrics that grow as the discs shrink (singular in particle size, never gated).
  std::string family;
  // Keys the scene still uses that are deprecated: one warning each, printed by the CLI
  // ("file: key: what it does now").
  std::vector<std::string> deprecations;
  Geometry geometry;
  Material material;
  std::array<SupportKind, 4> supports{SupportKind::none, SupportKind::none, SupportKind::none,
                                      SupportKind::none};
  std::array<EdgeLoad, 4> loads{};
  std::vector<Bearing> bearings;   // supports on points and parts of edges
  std::vector<PatchLoad> patches;  // loads on parts of edges
  DemSettings dem;
  FemSettings fem;
  AnalyticKind analytic = AnalyticKind::none;
  std::optional<PaperReference> paper;
  std::vector<Gate> gates;
  CompareSettings compare;
  long max_memory_mib = 0;  // budget for the peak resident memory of one run [MiB]
  // Keys given that the scene's solver, policy or kind does not use, one line each naming the
  // key and what would use it (scene_validate.cc); said at run time as warnings, never refused.
  std::vector<std::string> warnings;

  SupportKind support(Edge e) const { return supports[static_cast<int>(e)]; }
  const EdgeLoad& load(Edge e) const { return loads[static_cast<int>(e)]; }
  // Sum of all edge and patch loads [N].
  Vec2 total_load() const;
};

// Memory model of one run (peak resident set of the process, MiB): the process itself (deal.II,
// VTK, MPI libraries) plus a cost per DEM particle and per FEM DOF. The constants were measured
// with getrusage on the fixed beam (DEM 19k-308k particles, static and explicit: 3.7-4.4 KiB per
// particle; FEM 50k-445k DOFs, CHOLMOD: 1.8, 2.2, 2.7, 3.5 KiB per DOF for p = 1..4, UMFPACK
// about 1.8 times that) and rounded up; tests/test_robust.cc checks that the model bounds the
// measured peak. The DEM and the FEM run one after the other, so a run needs the larger. The DEM
// runs before the FEM stack is loaded (fem_reference/stack.h: bbm maps deal.II, Trilinos, PETSc
// and MPI only for a FEM solve), so its process base is the DEM-only executable's (13 MiB
// measured, 64 allowed); the FEM's includes those libraries (about 160 MiB). An explicit run
// holds neither K nor a factor since its lowest frequency is found without one (issue 27,
// dem/omega_min.h): 2.3 KiB per particle measured at 77k particles (190.8 MiB) while the VTK
// writer held the whole file; 1.7 KiB (143.9 MiB) since it makes one array at a time (issue 28,
// dem/vtk_xml.h), 2.5 allowed.
struct MemoryModel {
  static constexpr double base_mib = 256.0;
  static constexpr double dem_base_mib = 64.0;
  static constexpr double per_particle_kib = 5.0;
  static constexpr double explicit_per_particle_kib = 2.5;
  static double per_dof_kib(int degree, const std::string& solver) {
    return (1.5 + 0.6 * degree) * (solver == "umfpack" ? 2.0 : 1.0);
  }
  static double dem_mib(double particles, bool explicit_solver = false) {
    return dem_base_mib +
           (explicit_solver ? explicit_per_particle_kib : per_particle_kib) * particles / 1024.0;
  }
  static double fem_mib(const FemSettings& f, double dofs) {
    return base_mib + per_dof_kib(f.degree, f.solver) * dofs / 1024.0;
  }
  // Default budget: 80 % of this machine's physical memory.
  static long default_budget_mib();
};

// About how many particles the scene's packing makes (the budgets use it before any exists).
double estimated_particles(const Scene& s);

// One "--set key=value" override. The value is TOML (3, 0.5, "text", [1, 2]); a bare word that
// is not valid TOML is taken as a string, so `--set dem.packing=hexagonal` works unquoted.
struct Override {
  std::string key;
  std::string value;
};
Override parse_override(const std::string& assignment);  // throws InputError on "key" alone

// Load, apply overrides, validate. Throws InputError naming file (or "--set"), key and reason.
Scene load_scene(const std::string& path, const std::vector<Override>& overrides = {});
Scene parse_scene(const std::string& toml_text, const std::string& file_label,
                  const std::vector<Override>& overrides = {});

}  // namespace bbm

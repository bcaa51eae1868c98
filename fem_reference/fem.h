// The FEM reference: plane elasticity with deal.II 9.4 on the scene's rectangle.
//
// This header is plain C++: deal.II lives only in plane_elasticity*.cc and manufactured.cc (a
// deal.II translation unit costs ~30 s to compile). The solve hands back a CellField: for every
// active cell (an axis-aligned rectangle, since the mesh is a refined subdivided rectangle) the
// displacement and stress at the (p+1)^2 Gauss points. For Q_p elements on rectangles both u and
// sigma lie in Q_p (d/dx of Q_p is in P_{p-1} x P_p), so Lagrange interpolation through those
// points reproduces the FE fields exactly: every later question (point values, averages over a
// disc, section resultants, extremes) is answered from the CellField without deal.II.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cases/scene.h"
#include "cases/verdict.h"

namespace bbm::fem {

// Lame constants. Plane stress replaces lambda by lambda* = 2 lambda mu / (lambda + 2 mu).
struct Lame {
  double lambda = 0.0, mu = 0.0;
};
Lame lame(double young, double poisson, bool plane_strain);

// Component order of CellField values.
enum Component { kUx = 0, kUy = 1, kSxx = 2, kSyy = 3, kSxy = 4, kComponents = 5 };

struct CellField {
  int degree = 1;
  std::vector<double> nodes;               // the p+1 Gauss points on [0, 1]
  std::vector<std::array<double, 4>> box;  // x0, x1, y0, y1 per cell
  // values[(cell * kComponents + comp) * (p+1)^2 + a + (p+1) * b], a along x, b along y
  std::vector<double> values;
  int cells() const { return static_cast<int>(box.size()); }
};

// Questions asked of a solved field. Units: m and Pa; resultants per the body thickness.
class Sampler {
 public:
  Sampler() = default;
  Sampler(CellField field, double thickness);

  std::array<double, 2> displacement(double x, double y) const;
  // sigma_xx, sigma_yy, tau_xy at a point; on an edge or vertex shared by cells, the mean of the
  // cells there (the FE stress is discontinuous across cells).
  std::array<double, 3> stress(double x, double y) const;
  // Mean stress over the disc of centre (cx, cy) and radius r clipped to the body, by exact
  // integration in y and 16-point Gauss in x on pieces split where the circle crosses cell
  // edges. `area` (optional) receives the integrated area.
  std::array<double, 3> disc_average(double cx, double cy, double r, double* area = nullptr) const;

  struct Extremes {
    double uy_abs_max = 0, sx_max = 0, sx_min = 0, txy_abs_max = 0;
    // Where each extreme sits (the Gauss point or cell vertex that holds it).
    Location at_uy, at_sx_max, at_sx_min, at_txy;
  };
  // Over the Gauss points and the cell vertices (values extrapolated to the vertices).
  Extremes extremes() const;
  // The size (shorter side) of the smallest cell that holds the point: the local mesh size
  // at an extreme, which is what a singular extreme grows with. NaN outside the body.
  double cell_size_at(double x, double y) const;

  struct Resultants {
    double N = 0, V = 0, M = 0;  // N, V [N], M [N m] about the mid-height, sagging positive
  };
  // The tractions sigma e_x integrated over the vertical line at x (the direct definition).
  Resultants section_at_x(double x) const;
  // The same resultants by the weak form (the "free body" nodal-force sum of FE codes): with
  // w = chi(x) e (chi 0 left of the cell column [xa, xb] that holds x, linear across it, 1
  // right of it) the equilibrium a(u, w) = l(w) gives the force the right part exerts on the
  // left part as the column average (b / (xb - xa)) int_col sigma e_x dA, plus the statics of
  // the edge loads inside the column (uniform line loads q_top on y = ymax and q_bottom on
  // y = ymin, N/m). The moment uses w = chi(x) (-(y - yc), x - x0), a rigid rotation about the
  // cut point. For the exact field this equals section_at_x; for the FE field it is the
  // discrete equilibrium itself whenever w lies in the FE space and respects the supports (the
  // resultant is then exact statics, as in a determinate scene), and otherwise it converges as
  // a smooth functional does, not with the position of the cut inside its cell. Needs no
  // support on the top and bottom edges (their reactions would enter the identity).
  Resultants section_balanced(double x, Vec2 q_top, Vec2 q_bottom) const;
  // Mean of u_y along the horizontal line at height y.
  double mean_uy_along(double y) const;

  const CellField& field() const { return f_; }
  double thickness() const { return b_; }

 private:
  std::vector<int> cells_near(double x0, double x1, double y0, double y1) const;
  double interp(int cell, int comp, double xi, double eta) const;
  // section_balanced in phases (sampler.cc): the cut, the cell column that holds it on one
  // side, and the weak-form resultants over that column.
  struct Cut;
  struct Column;
  Column column_at(const Cut& cut, int side) const;
  Resultants column_resultants(const Cut& cut, const Column& col) const;
  CellField f_;
  double b_ = 1.0;
  // Uniform bucket grid over the cells, for point location.
  double gx0_ = 0, gy0_ = 0, gdx_ = 1, gdy_ = 1;
  int gnx_ = 1, gny_ = 1;
  std::vector<std::vector<int>> buckets_;
};

// One solve. The base mesh has cells about square with one cell across the shorter side;
// level l has 2^l cells across it (uniform), or l Kelly-adaptive steps from the base mesh.
struct LevelSolution {
  int level = 0;
  long dofs = 0;
  int cells = 0;
  int ranks = 1;
  double wall_s = 0.0;        // mesh + assembly + solve + post-processing
  double kelly_estimate = 0;  // sqrt(sum eta_K^2) of the Kelly estimator
  std::string solver;         // "cholmod", "umfpack" or "cg+amg"
  int iterations = 0;
  // Direct solves: the normwise backward error |r| / (|K| |x| + |f|) (infinity norms) after one
  // step of iterative refinement, and the relative change that step made to x.
  double backward_error = NAN, refinement_change = NAN;
  // Direct solves: an estimate of cond_2(K) (|K|_inf / lambda_min by inverse iteration); the
  // values of the level carry round-off of about cond(K) eps relative.
  double condition_estimate = NAN;
  Sampler sampler;
};

struct SolveOptions {
  int degree = 2;
  bool plane_strain = false;
  bool adaptive = false;  // refine the 30 % of cells with the largest Kelly indicator per step
  std::string direct_solver = "cholmod";  // serial: "cholmod" (supernodal LLT) or "umfpack"
  std::string vtu_path;   // converge(): write the finest field here (see Solver::write_vtu)
  // converge(): past fem.refinements, when the scene does not give it, the study goes on while
  // one of these is not settled (compare/requirements.h: the metrics a run must certify).
  std::set<std::string> required;
  // Fault injection for tests: the solve of this level throws SolverError as a failed
  // factorisation would (-1: never).
  int fail_at_level = -1;
};
// A plane-elasticity solver that keeps its mesh between solves (step-8 / step-40 shape).
// Serial (sparse direct: CHOLMOD or UMFPACK) in one process; parallel (p4est + Trilinos CG + AMG) when the MPI world has
// more than one rank. Throws SolverError naming the solver and the residual reached.
class Solver {
 public:
  Solver(const Scene& s, const SolveOptions& o);
  ~Solver();
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;
  LevelSolution solve();  // on the current mesh
  void refine();          // uniformly, or by Kelly (30 % of the cells) when adaptive
  // Write the last solution: displacement, sigma_xx, sigma_yy, tau_xy, von_mises (.vtu; under
  // MPI one piece per rank, <stem>_<rank>.vtu, and <stem>.pvtu). Returns the files written.
  std::vector<std::string> write_vtu(const std::string& path);
  int level() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
LevelSolution solve_level(const Scene& s, int level, const SolveOptions& o);

// -------------------------------------------------------------------------------------------
// Corner singularities (corners.cc). Where an edge that holds both displacements (fixed or
// pinned) meets a free edge at 90 degrees, plane elasticity has the Williams singularity
// sigma ~ r^(lambda - 1), lambda the smallest root in (0, 1) of the clamped-free eigen-equation
//   kappa^2 + 1 + 2 kappa cos(2 lambda alpha) = 4 lambda^2 sin^2(alpha)      (alpha = pi / 2)
// with kappa = (3 - nu) / (1 + nu) (plane stress) or 3 - 4 nu (plane strain); the derivation is
// in corners.cc. The other corners a rectangle's supports can make (roller-free, clamped-roller,
// free-free, clamped-clamped) have no stress singularity (lambda >= 1).
double kolosov_kappa(double nu, bool plane_strain);
// The eigen-equation's left minus right side, f(lambda) (zero at an eigenvalue).
double clamped_free_equation(double lambda, double kappa, double alpha);
// Its smallest root in (0, 1]: the Williams exponent of the clamped-free wedge of angle alpha.
double williams_clamped_free(double kappa, double alpha = M_PI / 2);
struct Corner {
  double x = 0, y = 0;
  double lambda = 1;  // Williams exponent: sigma ~ r^(lambda - 1); NaN: unknown (orthotropic)
};
// The scene's singular corners (clamped-free, for the scene's nu and the given plane).
std::vector<Corner> singular_corners(const Scene& s, bool plane_strain);

// -------------------------------------------------------------------------------------------
// Convergence of one metric over the levels of a study (convergence.cc, where the rules and
// the admissible orders are derived).
//
// What a metric is decides how fast it may converge: each kind has an admissible range of
// observed orders for the element degree p and the corner exponent lambda.
enum class MetricKind {
  displacement,    // a displacement at a point or averaged along a line (never singular)
  resultant,       // a section resultant (a functional of the solution; never singular)
  stress_average,  // a stress averaged over a particle's disc (integrable: never singular)
  point_stress,    // a stress at one point away from the corners
  stress_extreme   // the largest stress over the body: singular where it sits at a corner
};
const char* kind_name(MetricKind k);
// By the naming convention (compare/README, DESIGN.md): uy_* displacement, v_* / m_* resultant,
// sx_mid_* point stress, the other *_mpa extremes over the body; a "field_" prefix is ignored.
MetricKind default_metric_kind(const std::string& name);
// [lowest, highest] observed order a converging metric of this kind may show (see
// convergence.cc); `lambda` is the smallest Williams exponent of the scene (INFINITY: none).
std::array<double, 2> admissible_orders(MetricKind k, int degree, double lambda);

struct ConvergenceRow {
  int level = 0;
  long dofs = 0;
  double h = NAN;  // the mesh size the order is measured in (local at an extreme)
  double value = 0, change = NAN, order = NAN;
  Location where;  // extremes: where the value sits
};
struct ConvergedMetric {
  MetricKind kind = MetricKind::displacement;
  double value = NAN;         // finest level
  double extrapolated = NAN;  // Richardson value with the observed order (converged only)
  double order = NAN;         // last observed order (log of the change ratio over log h ratio)
  std::array<double, 2> admissible{NAN, NAN};  // the range the order had to lie in
  // The error bound whenever one was derived: the converged/exact estimate, and also the bound
  // of a not_converged value (above the tolerance); NaN when the evidence gives none.
  double bound = NAN;
  Verdict verdict;            // status, error_estimate (a bound), reason, exponents, location
  std::vector<ConvergenceRow> rows;
};
struct ConvergenceInput {
  std::vector<int> levels;
  std::vector<long> dofs;
  std::vector<double> values;
  std::vector<double> h;          // mesh size per level (local to the extreme for extremes)
  std::vector<Location> where;    // optional, per level
  // Per level, the relative round-off of its values (cond(K) eps, from
  // LevelSolution::condition_estimate; NaN: unknown): sets what counts as round-off.
  std::vector<double> noise;
  MetricKind kind = MetricKind::displacement;
  int degree = 2;
  double tolerance = 1e-4;        // relative, on max(|value|, 1e-3 scale)
  double scale = 0;               // the largest |value| of this unit in the study (0: |value|)
  std::vector<Corner> corners;    // singular corners (their smallest lambda bounds the orders)
};
ConvergedMetric analyse_convergence(const ConvergenceInput& in);

// One level's answers: metric name -> value, and for extremes where they sit and, when the
// name does not say it, what kind of metric it is. Converts from a plain map.
struct LevelAnswers {
  std::map<std::string, double> values;
  std::map<std::string, Location> where;
  std::map<std::string, MetricKind> kind;
  LevelAnswers() = default;
  LevelAnswers(std::map<std::string, double> v) : values(std::move(v)) {}  // NOLINT: implicit
};
using MetricFn = std::function<LevelAnswers(const Sampler&)>;

// The standard questions of a scene (DESIGN.md names): uy_max_mm, sx_max_mpa, sx_min_mpa,
// txy_abs_mpa (global extremes), uy_mid_mm (centre), uy_top_mean_mm, sx_mid_bottom_mpa,
// sx_mid_top_mpa (sigma_xx at midspan fibres), v_quarter_kn (|V| at x = W/4), m_mid_knm,
// m_end_knm (|M| at x = W/2 and x = 0).
std::map<std::string, double> standard_metrics(const Scene& s, const Sampler& smp);
// The same with the locations of the extremes (what converge() wants).
LevelAnswers standard_answers(const Scene& s, const Sampler& smp);
// The names standard_metrics answers.
const std::vector<std::string>& standard_metric_names();
// The section resultants of the scene at x: section_balanced with the scene's top and bottom
// edge loads when neither edge is supported, section_at_x otherwise.
Sampler::Resultants section(const Scene& s, const Sampler& smp, double x);

struct LevelSummary {
  int level = 0;
  long dofs = 0;
  int cells = 0;
  double wall_s = 0, kelly_estimate = 0;
  int iterations = 0;
  std::string solver;
  double backward_error = NAN, refinement_change = NAN, condition_estimate = NAN;
};
// One FEM solve per distinct continuum problem (fem_reference/cache.cc): the solved levels of a
// problem, on disk under `dir` (the build folder's cache/fem), keyed by continuum_key: the
// geometry, material, supports, loads, FEM options and the code's version, never dem.*. It
// holds each level's fields (the CellField, exact: questions asked of it give the same bits as
// of the solve) and the finest level's .vtu, no answers: what is asked of a level depends on
// the DEM (its particles, windows and values) and is asked again on every use. Entries are
// written atomically with a format, the code version in the key and a CRC-32 (cases/integrity.h);
// a missing or foreign entry is a miss, a corrupt one is reported, deleted and solved again;
// uniform refinement only.
std::string continuum_key(const Scene& s, const SolveOptions& o);
class LevelCache {
 public:
  LevelCache(std::string dir, std::string key);
  std::optional<LevelSolution> load(int level, double thickness) const;
  void save(const LevelSolution& ls) const;
  bool copy_vtu(int level, const std::string& to) const;  // false: not cached
  void save_vtu(int level, const std::string& from) const;
  const std::string& key() const { return key_; }
  // One line per corrupt entry met (a wrong size, checksum, format or value): the entry was
  // deleted and its level solved again, so the numbers are those of a solve.
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::string path(int level, const char* ext) const;
  void corrupt(const std::string& file, const std::string& why) const;
  std::string dir_, key_, stem_;
  mutable std::vector<std::string> problems_;
};
// Level solves performed by this process (Solver::solve calls): the cache's tests count them.
long solves_performed();
void count_solve();

struct Study {
  std::vector<LevelSummary> levels;
  int cached_levels = 0;        // levels read from the LevelCache instead of solved
  std::map<std::string, ConvergedMetric> metrics;
  LevelSolution finest;
  double wall_s = 0;
  bool reached_tolerance = false;
  bool budget_reached = false;  // stopped because the next level would exceed fem.max_dofs
  // Why the study stopped: "tolerance", "refinements", "budget" or "solver" (a level failed;
  // the levels before it are kept and `failure` says what happened).
  std::string stop_reason;
  std::string failure;
  std::set<std::string> gated;  // metrics whose error decided the stop
  std::vector<Corner> corners;  // the scene's singular corners (Williams exponents)
  std::vector<std::string> files;  // VTK files written
  std::vector<std::string> warnings;  // corrupt cache entries met (solved again)
};
// Solve level after level (from `first_level`, at most scene.fem.refinements) until every
// metric named in `stop_on` is exact, converged within tol (convergence.cc) or singular; the
// finest level's field is kept (and written to o.vtu_path). A level whose solve fails ends the
// study at the level before it (every metric not converged then says so); a failure of the
// first level is thrown (SolverError). `stop_on` names a metric not asked: InputError.
// With a cache, a level found there is not solved (its wall_s is the original solve's).
Study converge(const Scene& s, const SolveOptions& o, const MetricFn& metrics,
               const std::set<std::string>& stop_on, int first_level = 0,
               const LevelCache* cache = nullptr);

// MPI for the CLI and test mains (deal.II's MPI_InitFinalize, which also starts p4est and
// Trilinos). Initialised only when started by mpirun (or when forced), so a serial run pays
// nothing.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv, bool force = false);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  static int rank();
  static int size();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Manufactured solution on the unit square (all edges Dirichlet): u = (sin(pi x) sin(pi y),
// x y (1 - x)(1 - y)) with the body force it implies; L2 and H1-seminorm errors per level.
struct ManufacturedErrors {
  std::vector<double> h, l2, h1;
  std::vector<long> dofs;
};
ManufacturedErrors manufactured_study(int degree, int levels);

}  // namespace bbm::fem

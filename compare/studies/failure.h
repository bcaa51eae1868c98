// Where the methods fail (issue 14): the measurements behind `bbm study --failure NAME`, callable
// as a library so that the tests hold them against their predictions.
//
//  * stability: the explicit integrators (dem/explicit.h) against dt / dt_crit and the Rayleigh
//    damping; the observed boundary against the proven one (dem/README.md, "Time step").
//  * locking: Q1 one cell deep against the parasitic-shear closed form (below), error against
//    DOFs for Q1-Q4, volumetric locking in plane strain.
//  * corner: the clamped-free corner's stress against h, its rate against Williams' exponent.
#pragma once

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cases/scene.h"
#include "cases/verdict.h"
#include "compare/fem_warnings.h"
#include "dem/explicit.h"

namespace bbm::compare::failure {

// ---- Explicit stability -------------------------------------------------------------------------

// A model with its spectrum and the reference damping the map is scaled by: alpha_opt (the
// heavy-ball optimum, dem::default_damping) and beta_ref = 1 / omega_max (the printed scheme's
// default).
struct ExplicitCase {
  dem::Model model;
  dem::BondKernel kernel;
  dem::Spectrum spectrum;
  double alpha_opt = 0, beta_ref = 0;
};
ExplicitCase explicit_case(const Scene& s);

struct StabilityPoint {
  dem::Integrator scheme = dem::Integrator::central_difference;
  double dt_ratio = 0;                  // dt / dt_crit(the damping of this point)
  double alpha_ratio = 0, beta_ratio = 0;  // alpha / alpha_opt, beta / beta_ref
  double dt = 0, dt_crit = 0;
  dem::Outcome outcome = dem::Outcome::max_steps;  // max_steps: stalled
  long steps = 0;
  double residual = 0;
  double predicted_radius = 0;  // largest amplification radius over the spectrum (closed form)
  double measured_growth = 0;   // growth per step of the residual over the run's last stretch
  std::string failure;
};
// One run from rest at dt = dt_ratio * dt_crit (dt_crit for that damping). For the printed
// scheme with alpha = beta = 0 there is no stable step (dt_crit = 0): dt is then dt_ratio times
// the central-difference bound and the point is marked by dt_crit = 0.
StabilityPoint stability_point(const ExplicitCase& c, dem::Integrator scheme, double dt_ratio,
                               double alpha_ratio, double beta_ratio, long max_steps,
                               double residual_tol = 1e-6);

// The residual's growth per step over the last part of a history: (r_end / r_start)^(1/steps)
// over its last third (an unstable run's dominant mode has taken over by then).
double growth_per_step(const std::vector<std::pair<long, double>>& history);

// The observed boundary by bisection on dt / dt_crit in [lo, hi]: a run is unstable when the
// detector stops it within max_steps. Returns the midpoint of the last bracket.
struct Boundary {
  double lo = 0, hi = 0;  // stable at lo, stopped as unstable at hi (ratios to dt_crit)
  double observed() const { return 0.5 * (lo + hi); }
};
Boundary observed_boundary(const ExplicitCase& c, dem::Integrator scheme, double alpha_ratio,
                           double beta_ratio, double lo, double hi, int bisections,
                           long max_steps);

// ---- FEM locking and the corner -----------------------------------------------------------------

// q1_locking_ratio: compare/fem_warnings.h.

// The Williams exponent lambda of a clamped-free corner of opening alpha: the smallest root in
// (0, 1) of kappa^2 + 1 + 2 kappa cos(2 lambda alpha) = 4 lambda^2 sin^2 alpha (stresses go as
// r^(lambda - 1)); 1 when there is none. Solved by fem::williams_clamped_free
// (fem_reference/corners.cc derives the equation); this names it in the material's terms.
double williams_exponent(double nu, bool plane_strain, double alpha = 1.5707963267948966);

// sigma_xx at a clamped-free corner vertex of `s` on uniform levels first..last (degree p): the
// FE value there scales as h^(lambda - 1) on self-similar meshes, so successive differences
// shrink by 2^(lambda - 1) per level: observed 1 - lambda = log2(d_k / d_{k+1}).
struct CornerSeries {
  double x = 0, y = 0;
  std::vector<int> levels;
  std::vector<double> h, sx;        // cell size at the corner [m], sigma_xx there [Pa]
  std::vector<double> exponent;     // observed 1 - lambda from each pair of differences
  double williams = 0;              // 1 - lambda of Williams
};
CornerSeries corner_series(const Scene& s, int degree, int first, int last);

// The same corner in particle size (compare/studies/failure_corner.cc): the 2 x 1 m block clamped on the
// left, 250 kN/m on top (nu = 0.25, plane stress), mesh 2 at lambda 0.715, the DEM's sigma_xx
// maximum (the corner particle's window) at each spacing beside the FEM (Q3, Kelly-adaptive to
// eight steps) asked at the same window and disc.
struct DemCornerPoint {
  double spacing = 0;
  long particles = 0;
  Location at;                   // the DEM extreme's particle
  double dem = NAN, fem = NAN;   // window averages [MPa]: the DEM's, the FEM's at the same window
  double dem_disc = NAN, fem_disc = NAN;  // eq. (10) against the disc average there [MPa]
  Verdict fem_verdict;           // the FEM's window value's own verdict
  Verdict ratio_verdict;         // DEM / FEM's: the weaker of its two sides (cases/verdict.h)
  long fem_dofs = 0;
  std::string refused;
};
struct DemCornerSeries {
  std::vector<DemCornerPoint> points;
  double williams = 0;  // 1 - lambda of Williams
  // Per halving of the spacing, between consecutive points: log2 of the DEM's growth (the
  // exponent if the regular part were nil); log2 of the change of DEM / FEM (the DEM's exponent
  // minus the FEM's); and the FEM's exponent from successive differences (the regular part
  // cancels; NAN for the first two).
  std::vector<double> dem_value_exponent, ratio_exponent, fem_difference_exponent;
};
Scene corner_block(double spacing);
DemCornerSeries dem_corner_series(const std::vector<double>& spacings);

// The studies' beam: the paper's fixed beam (clamped both ends, 250 kN/m on the top edge,
// E = 30 GPa, nu = 0.25, plane stress) of width x height, mesh 2 at `spacing`, lambda 0.715.
Scene study_beam(double width, double height, double spacing);

// ---- DEM resolution (compare/studies/failure_resolution.cc) -------------------------------------------
// One point of the resolution study: the fixed beam (h = 1 m, L = slenderness m) at `rows`
// rows across the depth, `packing`, `lambda` (paper policy: E_bond = E), compared by
// compare_case; per metric (uy_mid_mm, sx_mid_bottom_mpa, m_mid_knm) DEM, FEM, DEM/FEM and the
// ratio's verdict. `refused`: why there is no comparison (a packing or solve that refused).
struct ResolutionValue {
  double dem = 0, fem = 0, ratio = 0;
  Verdict verdict;
};
struct ResolutionPoint {
  std::string sweep;  // "rows", "slenderness" or "lambda"
  Packing packing = Packing::square_centered;
  int rows = 10;
  double slenderness = 6, lambda = 0.715;
  long particles = 0;
  std::map<std::string, ResolutionValue> values;
  std::string refused;
};
// The points of one sweep: rows 2-40 per packing at its Table 2 lambda (L/h = 6); L/h 2-200 at
// 10 rows (mesh 2); lambda 0.1-2 (mesh 2, 10 rows, L/h = 6). quick: three points each.
std::vector<ResolutionPoint> resolution_points(const std::string& sweep, bool quick);
// Solves one point (DEM and FEM; the FEM through the level cache in `fem_cache_dir`, if any).
void solve_resolution_point(ResolutionPoint& p, const std::string& fem_cache_dir);
// All three sweeps: resolution.json, .csv, .svg and .md (a table per sweep) in `dir`.
int study_resolution(const std::string& dir, bool quick, std::ostream& out);

// ---- Solver limits (compare/studies/failure_solver.cc) ------------------------------------------------
// One slenderness of the fixed beam (h = 1 m, 10 rows, mesh 2, lambda 0.715): the static DEM
// solve's and the FEM's finest level's backward error, refinement change and condition
// estimate (floor = cond eps); the explicit run at the optimal damping and 0.99 dt_crit against
// kappa(M^-1 K) and N_opt, made only when N_opt x bonds <= explicit_budget (bond-steps).
struct SolverLimitPoint {
  double slenderness = 0;
  long particles = 0, bonds = 0;
  double dem_backward_error = NAN, dem_refinement_change = NAN, dem_condition = NAN,
         dem_floor = NAN;
  int fem_level = -1;
  long fem_dofs = 0;
  double fem_backward_error = NAN, fem_refinement_change = NAN, fem_condition = NAN,
         fem_floor = NAN, fem_tolerance = NAN;
  Verdict fem_uy_verdict;  // the FEM's midspan deflection: where round-off stops the study
  double omega_min = NAN, omega_max = NAN, kappa = NAN, n_opt = NAN;
  bool explicit_ran = false;
  long explicit_steps = 0;
  dem::Outcome explicit_outcome = dem::Outcome::max_steps;
  std::string explicit_note, refused;
};
SolverLimitPoint solver_limit_point(double slenderness, double explicit_budget,
                                    const std::string& fem_cache_dir);
// solver.json, .csv, .svg, .md in `dir`: L/h 2-200 (quick: 2, 6, 24).
int study_solver(const std::string& dir, bool quick, std::ostream& out);

// ---- The study command --------------------------------------------------------------------------

// PNG_PATH drawn from JSON_PATH by compare/report/failure_charts.py when python3 has matplotlib:
// "" when drawn, else why not (the SVG beside it is drawn without Python).
std::string draw_chart_png(const std::string& json_path, const std::string& png_path);
// DIR/NAME.json, .csv, .svg and .md written atomically, NAME.png drawn, one line said on `out`.
void write_study(const std::string& dir, const std::string& name, const nlohmann::json& j,
                 const std::string& csv, const std::string& svg, const std::string& md,
                 std::ostream& out);

// The names `bbm study --failure` takes (and "all").
const std::vector<std::string>& failure_study_names();
// Runs one study (or all), writes NAME.json, NAME.csv (atomically), NAME.svg and, when Python's
// matplotlib is there, NAME.png via compare/report/failure_charts.py, and NAME.md (the "Where the
// methods fail" section); prints a summary. Returns the exit code (0; InputError for an unknown
// name or an unusable folder).
int run_failure_study(const std::string& name, const std::string& out_dir, bool quick,
                      std::ostream& out);

}  // namespace bbm::compare::failure

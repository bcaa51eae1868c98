// Where the methods fail (issue 14): the suite held to its own predictions (label accuracy;
// the corner and the study command are in test_failure_slow.cc, label slow).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cases/scene.h"
#include "compare/studies/failure.h"
#include "dem/diagnostics.h"
#include <algorithm>
#include <filesystem>
#include <sys/wait.h>
#include "dem/explicit.h"
#include "dem/run.h"
#include <Eigen/SparseCholesky>
#include "fem_reference/fem.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::compare::failure;
using dem::Integrator;
using dem::Outcome;

namespace {
// A small fixed beam (2 m x 0.5 m, mesh 2 at spacing 0.1: 6 rows of large discs) that
// integrates in a few hundred steps.
Scene small_beam() {
  Scene s = test::fixed_beam_scene(0.1);
  s.geometry = {2.0, 0.5, 1.0};
  return s;
}
}  // namespace

// The observed stability boundary against the proven one (dem/README.md, "Time step"), both
// integrators, three damping settings each: dt_crit is the bound of each mode's 2 x 2
// amplification matrix (Jury), with omega_max from Lanczos to 1e-4. A run from rest at 0.98
// dt_crit must converge (every mode's radius below 1) and one at 1.02 dt_crit must be stopped
// as unstable (the stiffest mode's radius is then 1.04 to 1.45 per step: the closed form of
// amplification_radius, so the detector's 1e4 growth comes within a few hundred steps): the
// observed boundary lies within 2 % of the predicted one. The damping settings move the
// predicted boundary: central differences with alpha_opt and beta = 0, 0.5, 2 / omega_max
// (zeta of the stiffest mode about 0, 0.25, 1: W_crit = 2, 1.56, 0.83), the printed scheme with
// beta = 1, 2, 4 / omega_max (zeta 0.5, 1, 2: W_crit = 2, 1, 0.5).
TEST(Failure, ObservedStabilityBoundaryWithinTwoPercentOfThePredictedOne) {
  const ExplicitCase c = explicit_case(small_beam());
  struct Setting {
    Integrator s;
    double beta_ratio;
  };
  for (const Setting k : {Setting{Integrator::central_difference, 0.0},
                          Setting{Integrator::central_difference, 0.5},
                          Setting{Integrator::central_difference, 2.0},
                          Setting{Integrator::printed_eq2_4, 1.0},
                          Setting{Integrator::printed_eq2_4, 2.0},
                          Setting{Integrator::printed_eq2_4, 4.0}}) {
    const std::string what =
        std::string(dem::integrator_name(k.s)) + " beta/beta_ref = " + std::to_string(k.beta_ratio);
    const StabilityPoint below = stability_point(c, k.s, 0.98, 1.0, k.beta_ratio, 100000);
    EXPECT_EQ(below.outcome, Outcome::converged) << what << ": " << below.failure;
    EXPECT_LT(below.predicted_radius, 1.0) << what;
    const StabilityPoint above = stability_point(c, k.s, 1.02, 1.0, k.beta_ratio, 100000);
    EXPECT_EQ(above.outcome, Outcome::unstable) << what;
    EXPECT_GT(above.predicted_radius, 1.0) << what;
    // The measured growth per step of the unstable run against the stiffest mode's radius:
    // the last third of the history is dominated by the growing mode; 5 % allows for the
    // decaying modes still in the residual there (the measured rate is the lower).
    EXPECT_NEAR(above.measured_growth, above.predicted_radius, 0.05 * above.predicted_radius)
        << what;
  }
}

// Steps to converge at the optimal damping within 1.5 x the spectral estimate: with alpha_opt
// and dt = 2 / (omega_max + omega_min) (0.99 dt_crit is within 1 % of it: dt_crit =
// 2 (sqrt(1 + e^2) - e) / omega_max, e = omega_min / (omega_min + omega_max)), the central-
// difference scheme is the heavy-ball iteration with optimal step and momentum, whose rate
// rho = (omega_max - omega_min) / (omega_max + omega_min) gives N_opt = ln(tol) / ln(rho)
// (dem/README.md). The residual is a weighted force norm rather than the energy norm the rate
// is proven in: the 1.5 allows the ratio of the two norms at the start (a constant, paid once),
// ln(cond of the weight) / ln(1 / rho) steps, and the 1 % longer step. The two shipped beams
// and the small one.
TEST(Failure, StepsAtTheOptimalDampingWithinOneAndAHalfTimesTheSpectralEstimate) {
  std::vector<Scene> scenes = {small_beam(),
                               load_scene(std::string(BBM_SOURCE_DIR) + "/cases/fixed_beam.toml"),
                               load_scene(std::string(BBM_SOURCE_DIR) + "/cases/cantilever.toml")};
  for (const Scene& s : scenes) {
    const ExplicitCase c = explicit_case(s);
    const double n_opt = dem::optimal_steps(c.spectrum.omega_min, c.spectrum.omega_max, 1e-6);
    const StabilityPoint p = stability_point(c, Integrator::central_difference, 0.99, 1.0, 0.0,
                                             static_cast<long>(10 * n_opt));
    EXPECT_EQ(p.outcome, Outcome::converged) << s.name;
    EXPECT_LE(p.steps, 1.5 * n_opt) << s.name << ": N_opt = " << n_opt;
  }
}

// Q1 one cell deep locks in bending by the closed form of compare/studies/failure_fem.cc (derived there
// and in dem/README.md): 1 / (1/(1 - nu'^2) + (a/b)^2 / (2 (1 + nu'))), a/b = 1 for the square
// cells of level 0. The fixed beam's midspan deflection is not pure bending: its Timoshenko
// shear share S/B = (q L^2 / (8 kappa G A)) / (q L^4 / (384 E I)) = 4 (E/G) / kappa (h/L)^2
// (kappa = 5/6; E -> E/(1 - nu^2) in plane strain), which the bending formula does not speak
// for, and the clamped ends' zones are of the same order; so |ratio - formula| <= S/B. The
// reference is Q4 at level 1 (Q3 at level 2 agrees with it to 1e-4 here, below every bound).
// Plane stress nu = 0, 0.25, 0.4 and plane strain 0.25 and 0.49 (volumetric locking on top:
// the formula falls to 0.075), at L/h = 24 and 40 (at 40 the Q4 reference of plane strain
// nu = 0.49 is refused by the FEM's backward-error check, residual 1.2e-8: a solver limit).
TEST(Failure, Q1OneCellDeepLocksByItsClosedForm) {
  struct Case {
    double nu;
    bool plane_strain;
  };
  for (const Case k : {Case{0.0, false}, Case{0.25, false}, Case{0.4, false}, Case{0.25, true},
                       Case{0.49, true}})
    for (double L : {24.0, 40.0}) {
      if (k.nu > 0.45 && L > 24.0) continue;  // the reference is refused there (above)
      Scene s = test::fixed_beam_scene(0.1);
      s.geometry = {L, 1.0, 1.0};
      s.material.poisson = k.nu;
      fem::SolveOptions o;
      o.plane_strain = k.plane_strain;
      o.degree = 1;
      const double q1 = fem::solve_level(s, 0, o).sampler.displacement(L / 2, 0.5)[1];
      o.degree = 4;
      const double ref = fem::solve_level(s, 1, o).sampler.displacement(L / 2, 0.5)[1];
      const double e_over_g = k.plane_strain ? 2.0 / (1.0 - k.nu) : 2.0 * (1.0 + k.nu);
      const double shear_share = 4.0 * e_over_g / (5.0 / 6.0) / (L * L);
      EXPECT_NEAR(q1 / ref, q1_locking_ratio(1.0, k.nu, k.plane_strain), shear_share)
          << "nu = " << k.nu << (k.plane_strain ? " plane strain" : " plane stress")
          << ", L/h = " << L;
    }
  // The 68 %: nu = 0.25 plane stress, square cells.
  EXPECT_NEAR(q1_locking_ratio(1.0, 0.25, false), 1.0 / (1.0 / 0.9375 + 0.4), 1e-15);
  EXPECT_NEAR(q1_locking_ratio(1.0, 0.25, false), 0.682, 5e-4);
}

// ---- Run-time warnings ---------------------------------------------------------------------------

// Q1 in bending and low-order elements in near-incompressible plane strain are said; degree 2
// in plane stress, and Q1 on the axially loaded column, are not.
TEST(FailureWarnings, FemLockingFiresWhereItShouldAndNowhereElse) {
  Scene s = test::fixed_beam_scene(0.1);
  EXPECT_TRUE(in_bending(s));
  EXPECT_TRUE(fem_warnings(s).empty());
  s.fem.degree = 1;
  ASSERT_EQ(fem_warnings(s).size(), 1u);
  EXPECT_NE(fem_warnings(s)[0].find("Q1 locks in shear"), std::string::npos);
  EXPECT_NE(fem_warnings(s)[0].find("68.2 %"), std::string::npos);  // the closed form, a/b = 1
  s.fem.degree = 2;
  s.material.poisson = 0.49;
  EXPECT_TRUE(fem_warnings(s).empty());  // plane stress: no volumetric constraint
  s.fem.plane_strain = true;
  ASSERT_EQ(fem_warnings(s).size(), 1u);
  EXPECT_NE(fem_warnings(s)[0].find("lock volumetrically"), std::string::npos);
  s.fem.degree = 3;
  EXPECT_TRUE(fem_warnings(s).empty());
  Scene col = load_scene(std::string(BBM_SOURCE_DIR) + "/cases/axial_mesh1.toml");
  EXPECT_FALSE(in_bending(col));
  col.fem.degree = 1;
  EXPECT_TRUE(fem_warnings(col).empty());
}

// No shipped case draws a new warning (so `bbm verify` stays as it was).
TEST(FailureWarnings, ShippedCasesDrawNoFemWarning) {
  for (const char* n : {"axial_mesh1", "axial_mesh2", "axial_mesh3", "cantilever", "fixed_beam",
                        "fixed_beam_s025", "fixed_beam_s050", "simply_supported",
                        "three_point_bending"}) {
    const Scene s = load_scene(std::string(BBM_SOURCE_DIR) + "/cases/" + n + ".toml");
    EXPECT_TRUE(fem_warnings(s).empty()) << n;
  }
}

// Explicit runs: damping 10 times below the optimum and a step count beyond 3 N_opt (a time
// step of 0.2 dt_crit needs about 5 times the steps: the rate per step scales with dt) are
// said; the default damping at the default dt_factor 0.9 (about 1.2 N_opt) is not.
TEST(FailureWarnings, ExplicitDampingAndStepCount) {
  Scene s = small_beam();
  s.dem.solver = DemSolver::explicit_dynamics;
  const dem::ExplicitRun ok = dem::run_explicit(s, s.dem.lambda(), Integrator::central_difference);
  ASSERT_FALSE(ok.failed());
  EXPECT_TRUE(dem::explicit_warnings(ok).empty());
  Scene low = s;
  low.dem.alpha = 0.1 * dem::default_damping(Integrator::central_difference, ok.spectrum).alpha;
  low.dem.max_steps = 20000;
  const dem::ExplicitRun r = dem::run_explicit(low, s.dem.lambda(), Integrator::central_difference);
  const auto w = dem::explicit_warnings(r);
  ASSERT_FALSE(w.empty());
  EXPECT_NE(w[0].find("0.1 times the optimum"), std::string::npos) << w[0];
  Scene slow = s;
  slow.dem.dt_factor = 0.2;
  const dem::ExplicitRun q = dem::run_explicit(slow, s.dem.lambda(), Integrator::central_difference);
  ASSERT_FALSE(q.failed());
  const auto wq = dem::explicit_warnings(q);
  ASSERT_EQ(wq.size(), 1u);
  EXPECT_NE(wq[0].find("steps,"), std::string::npos) << wq[0];
}

// The static DEM's "exact" carries its round-off as the error bar (dem/run.cc), not 0. At
// L/h = 100 (10 rows, cond(K) about 3e9) the refinement step changes x by about 3e-8 relative.
// Against a reference in extended precision (Eigen's SimplicialLDLT in long double, 64-bit
// mantissa: its own round-off cond(K) 5e-20, below 2e-10 relative, well under the bar being
// tested) the suite's error must lie within its bar; the old bar of 0 fails. And round-off
// cannot be below eps relative to the largest translation.
TEST(SolverLimits, StaticDemErrorBarBoundsItsRoundOff) {
  const Scene s = study_beam(100.0, 1.0, 0.1);
  const dem::DemRun run = dem::run_dem(s, s.dem.lambda());
  ASSERT_EQ(run.displacement.status, Status::exact);
  const Eigen::VectorXd& u1 = run.result.u;
  double umax = 0;
  for (int k = 0; k < u1.size(); ++k)
    if (k % 3 != 2) umax = std::max(umax, std::abs(u1[k]));
  const double e1 = run.displacement.error_estimate;
  EXPECT_GE(e1, std::numeric_limits<double>::epsilon() * umax);
  const dem::Model& m = run.model;
  std::vector<int> reduced(m.dofs(), -1);
  int nf = 0;
  for (int d = 0; d < m.dofs(); ++d)
    if (!m.held[d]) reduced[d] = nf++;
  using SpL = Eigen::SparseMatrix<long double>;
  const SpL K = dem::assemble_free_lower(m, reduced, nf).cast<long double>();
  Eigen::Matrix<long double, Eigen::Dynamic, 1> rhs(nf);
  for (int d = 0; d < m.dofs(); ++d)
    if (reduced[d] >= 0) rhs[reduced[d]] = m.f_ext[d];
  Eigen::SimplicialLDLT<SpL, Eigen::Lower> ldlt(K);
  Eigen::Matrix<long double, Eigen::Dynamic, 1> x = ldlt.solve(rhs);
  x += ldlt.solve(rhs - K.selfadjointView<Eigen::Lower>() * x);
  double err = 0;
  for (int d = 0; d < m.dofs(); ++d)
    if (reduced[d] >= 0 && d % 3 != 2)
      err = std::max(err, static_cast<double>(std::abs(u1[d] - x[reduced[d]])));
  EXPECT_GT(err, 0.0);  // round-off there is, so a bar of 0 is wrong
  EXPECT_LE(err, e1) << "umax " << umax;
}

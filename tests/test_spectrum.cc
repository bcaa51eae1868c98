// The explicit solver's spectrum (issue 13): omega_max a proven upper bound, omega_min the lowest
// natural frequency, both against a dense eigensolve of the same lumped system on small lattices
// of the three packings.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dem/explicit.h"
#include "dem/model.h"
#include "dense_spectrum.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;
using bbm::test::Dense;
using bbm::test::dense_spectrum;

namespace {

// A 1.2 m x 0.4 m clamped-clamped beam: 60-190 free DOFs per packing at spacing 0.1 m, so the
// dense solve takes milliseconds.
Scene small_beam(Packing p, double spacing) {
  Scene s = test::fixed_beam_scene(spacing);
  s.geometry = {1.2, 0.4, 1.0};
  s.dem.packing = p;
  return s;
}

}  // namespace

// omega_max >= the largest natural frequency (a proven bound: Collatz-Wielandt on |A|, which
// dominates every eigenvalue of A; the 1e-12 allows for the round-off of the two computations,
// each ~1e-15 relative over row sums of a few dozen terms). It is never looser than Gershgorin's
// row sum (d = 1 is the first iterate of the minimum). omega_min on the factorisation path is
// Lanczos on K^-1 converged to 1e-6 in the eigenvalue 1/omega^2, so 1e-6 relative in omega with
// a factor 2 to spare.
TEST(Spectrum, BoundsBracketADenseEigensolve) {
  for (Packing p : {Packing::square, Packing::square_centered, Packing::hexagonal}) {
    const Model m = build_model(small_beam(p, 0.1), 0.715);
    const Dense d = dense_spectrum(m);
    const Spectrum sp = estimate_spectrum(m, BondKernel::build(m), OmegaMinMethod::factorisation);
    EXPECT_GE(sp.omega_max, d.omega_max * (1 - 1e-12)) << packing_name(p);
    EXPECT_LE(sp.omega_max, omega_max_bound(d.K_lower, d.inv_sqrt_m, 0) * (1 + 1e-12))
        << packing_name(p);
    EXPECT_NEAR(sp.omega_min, d.omega_min, 2e-6 * d.omega_min) << packing_name(p);
    EXPECT_EQ(sp.omega_max_method, "collatz-wielandt bound");
  }
}

// The default omega_min (LOBPCG, two-level preconditioner; dem/omega_min.h) brackets the dense
// eigensolve's: omega_min_upper is a Rayleigh quotient (>= the lowest eigenvalue by
// Courant-Fischer, 1e-12 for round-off), omega_min the estimate's lower end (the property under
// test), and the bracket is at most what the spectrum asks for (stop at an estimated error of
// 1e-5 in omega^2, lower end ten such errors below: (upper - lower) / lower <= 5e-5 to first
// order; 1.01 for the second order). Scenes: the three packings, and the hexagonal one with the
// section policy's wall anchors (anchored and held DOFs in the coarse space), at two sizes.
// The bond-by-bond omega_max bound is the assembled one (the same matrix |A|), to round-off.
TEST(Spectrum, TwoLevelOmegaMinBracketsTheDenseEigensolve) {
  for (Packing p : {Packing::square, Packing::square_centered, Packing::hexagonal})
    for (double spacing : {0.1, 0.05})
      for (bool anchors : {false, true}) {
        if (anchors && p != Packing::hexagonal) continue;
        Scene sc = small_beam(p, spacing);
        sc.dem.wall_anchors = anchors;
        const Model m = build_model(sc, 0.715);
        const Dense d = dense_spectrum(m);
        const Spectrum sp = estimate_spectrum(m);
        const std::string what = std::string(packing_name(p)) + " " + std::to_string(spacing) +
                                 (anchors ? " anchored" : "");
        EXPECT_EQ(sp.omega_min_method, "lobpcg two-level") << what;
        EXPECT_LE(sp.omega_min, d.omega_min * (1 + 1e-12)) << what;
        EXPECT_GE(sp.omega_min_upper, d.omega_min * (1 - 1e-12)) << what;
        EXPECT_LE(sp.omega_min_error, 1.01 * 5e-5) << what;
        EXPECT_NEAR(sp.omega_max, omega_max_bound(d.K_lower, d.inv_sqrt_m, 30),
                    1e-12 * sp.omega_max)
            << what;
      }
}

// Gershgorin's row sum is a bound too (iterations = 0), and the bound never rises with more
// power steps (it is the least over the iterates).
TEST(Spectrum, MorePowerStepsNeverLoosenTheBound) {
  const Model m = build_model(small_beam(Packing::square_centered, 0.05), 0.715);
  const Dense d = dense_spectrum(m);
  double last = INFINITY;
  for (int it : {0, 1, 5, 30, 100}) {
    const double b = omega_max_bound(d.K_lower, d.inv_sqrt_m, it);
    EXPECT_GE(b, d.omega_max * (1 - 1e-12)) << it;
    EXPECT_LE(b, last) << it;
    last = b;
  }
}

// The stability the suite promises (dem/README.md): dt = dt_factor * dt_crit from these bounds is
// below the true critical step 2 (sqrt(1 + zeta^2) - zeta) / omega of every mode, checked on the
// dense eigenvalues of the small beam with the default damping.
TEST(Spectrum, DefaultStepIsStableForEveryDenseMode) {
  for (Packing p : {Packing::square, Packing::square_centered, Packing::hexagonal}) {
    const Model m = build_model(small_beam(p, 0.1), 0.715);
    const Dense d = dense_spectrum(m);
    const Spectrum sp = estimate_spectrum(m);
    const Damping dmp = default_damping(Integrator::central_difference, sp);
    const double dt = 0.9 * critical_dt(Integrator::central_difference, dmp, sp.omega_min,
                                        sp.omega_max);
    EXPECT_LE(amplification_radius(Integrator::central_difference, d.omega_max * dt,
                                   dmp.zeta(d.omega_max)),
              1.0)
        << packing_name(p);
  }
}

// Explicit dynamics reach the static state (label accuracy).
#include <gtest/gtest.h>

#include "cases/scene.h"
#include "dem/explicit.h"
#include "dem/model.h"

using namespace bbm;
using namespace bbm::dem;

namespace {
Scene load(const char* name) {
  return load_scene(std::string(BBM_SOURCE_DIR "/cases/") + name);
}
}  // namespace

// Explicit runs reach the static state: displacement within 1e-4 relative (the residual
// tolerance 1e-6 bounds the error of the dominant low modes by about 1e-6 / their share of the
// load; 1e-4 leaves room for the higher ones), and in at most twice the steps the spectrum
// allows.
TEST(ExplicitAccuracy, ColumnAndFixedBeamReachTheStaticState) {
  for (const char* name : {"axial_mesh2.toml", "fixed_beam.toml"}) {
    for (Integrator s : {Integrator::central_difference, Integrator::printed_eq2_4}) {
      const Scene sc = load(name);
      const double lam = sc.dem.lambda();
      const Result st = run_static(sc, lam);
      const ExplicitRun ex = run_explicit(sc, lam, s);
      EXPECT_TRUE(ex.stats.converged) << name;
      EXPECT_LT((ex.result.u - st.u).norm(), 1e-4 * st.u.norm()) << name << integrator_name(s);
      const double opt = optimal_steps(ex.spectrum.omega_min, ex.spectrum.omega_max, 1e-6);
      EXPECT_LE(ex.stats.steps, 2.0 * opt) << name << " " << integrator_name(s);
      EXPECT_LT(ex.dt, ex.dt_crit);
    }
  }
}


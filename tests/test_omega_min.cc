// omega_min without a factorisation (issue 27, dem/omega_min.h) against the factorisation's
// shift-invert Lanczos (the exact path, converged to 1e-6 in 1 / omega^2), on every shipped
// scene run explicitly (label accuracy).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "cases/errors.h"
#include "cases/scene.h"
#include "dem/explicit.h"
#include "dem/model.h"

using namespace bbm;
using namespace bbm::dem;
namespace fs = std::filesystem;

namespace {
std::vector<std::string> shipped_scenes() {
  std::vector<std::string> paths;
  for (const auto& e : fs::directory_iterator(BBM_SOURCE_DIR "/cases"))
    if (e.path().extension() == ".toml") paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  return paths;
}
}  // namespace

// Every shipped scene with dem.solver = "explicit" (the scenes the explicit solver refuses at
// load, those on rotating bearing plates, are counted and skipped), default damping and step:
//  * the two-level estimate brackets the exact omega_min: omega_min <= exact <= omega_min_upper
//    (the upper end is a Rayleigh quotient, a proof; the lower end is the estimate tested here),
//    each side with 2e-6 for the exact path's own Lanczos tolerance (1e-6 in 1 / omega^2);
//  * the run converges exactly when the exact-omega_min run does, in steps within 5 % of it
//    (the requirement; dem/README.md derives N / N* <= 1 / (1 - w) for a damping
//    omega_min low by the relative width w, about 1 + 1e-4 here, plus the residual check's
//    granularity of 10 steps).
TEST(OmegaMin, StepsWithinFivePercentOfTheExactOmegaMinOnEveryShippedScene) {
  int ran = 0, refused = 0;
  const std::vector<std::string> paths = shipped_scenes();
  for (const std::string& path : paths) {
    Scene sc;
    try {
      sc = load_scene(path, {{"dem.solver", "explicit"}});
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("rotating bearing plate"), std::string::npos) << path;
      ++refused;
      continue;
    }
    const double lam = sc.dem.lambda();
    const ExplicitRun exact = run_explicit(sc, lam, Integrator::central_difference, 1, nullptr,
                                           OmegaMinMethod::factorisation);
    const ExplicitRun fast = run_explicit(sc, lam, Integrator::central_difference, 1);
    const Spectrum& e = exact.spectrum;
    const Spectrum& f = fast.spectrum;
    EXPECT_EQ(f.omega_min_method, "lobpcg two-level") << path;
    EXPECT_LE(f.omega_min, e.omega_min * (1 + 2e-6)) << path;
    EXPECT_GE(f.omega_min_upper, e.omega_min * (1 - 2e-6)) << path;
    EXPECT_EQ(f.omega_max, e.omega_max) << path;  // the same bound, computed the same way
    EXPECT_EQ(fast.stats.converged, exact.stats.converged) << path;
    EXPECT_NEAR(static_cast<double>(fast.stats.steps), static_cast<double>(exact.stats.steps),
                0.05 * static_cast<double>(exact.stats.steps))
        << path;
    std::printf("%s: omega_min exact %.9g, two-level [%.9g, %.9g] (%d iterations), steps %ld "
                "against %ld (%+.2f %%), spectrum %.3f s against %.3f s\n",
                fs::path(path).stem().c_str(), e.omega_min, f.omega_min, f.omega_min_upper,
                f.omega_min_iterations, fast.stats.steps, exact.stats.steps,
                100.0 * (static_cast<double>(fast.stats.steps) / exact.stats.steps - 1.0),
                f.wall_s, e.wall_s);
    ++ran;
  }
  EXPECT_EQ(ran + refused, static_cast<int>(paths.size()));  // none skipped for another reason
  EXPECT_GT(ran, refused);
}

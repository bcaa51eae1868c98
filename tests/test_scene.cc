// Scene loading: the shipped scenes load, values and defaults land where the schema says, and
// every kind of bad input is refused with a message naming file, key and reason.
#include <gtest/gtest.h>

#include "test_util.h"

#include <filesystem>
#include <regex>

#include "cases/scene.h"

using namespace bbm;

namespace {

const std::string kBase = bbm::test::kSmallColumnToml;

// Replace the first line starting with `key =` by `line` (or delete it when line is empty).
std::string edit(const std::string& key, const std::string& line) {
  std::regex re("\\n" + key + " = [^\\n]*");
  return std::regex_replace(kBase, re, line.empty() ? std::string() : "\n" + line,
                            std::regex_constants::format_first_only);
}

// Parse and return the error message (empty if it parsed).
std::string error_of(const std::string& text, const std::vector<Override>& sets = {}) {
  try {
    parse_scene(text, "bad.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Scene, ShippedScenesLoad) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(BBM_SOURCE_DIR "/cases")) {
    if (e.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_scene(e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(Scene, ValuesDefaultsAndTotalForce) {
  const Scene s = parse_scene(kBase, "t.toml");
  EXPECT_EQ(s.name, "t");
  EXPECT_DOUBLE_EQ(s.geometry.height, 2.0);
  EXPECT_DOUBLE_EQ(s.material.density, 2500.0);  // documented default
  EXPECT_EQ(s.support(Edge::bottom), SupportKind::fixed);
  EXPECT_EQ(s.support(Edge::top), SupportKind::none);
  // total_force / edge length: 15 MN over the 1 m top edge.
  EXPECT_TRUE(s.load(Edge::top).given_as_total);
  EXPECT_DOUBLE_EQ(s.load(Edge::top).line_load.y, -15e6);
  EXPECT_DOUBLE_EQ(s.total_load().y, -15e6);
  EXPECT_EQ(s.dem.lambdas, std::vector<double>{0.7});
  EXPECT_EQ(s.dem.solver, DemSolver::static_solve);
  EXPECT_EQ(s.fem.degree, 2);
}

// material.stiffness is read as given, [C11, C12, C22, C66] in Pa, and is absent by default.
TEST(Scene, OrthotropicStiffnessIsReadAsGiven) {
  EXPECT_FALSE(parse_scene(kBase, "t.toml").material.stiffness.has_value());
  const Scene s = parse_scene(
      kBase, "t.toml", {parse_override("material.stiffness=[3.1e10, 5.6e9, 3.0e10, 1.2e10]")});
  ASSERT_TRUE(s.material.stiffness.has_value());
  EXPECT_EQ(*s.material.stiffness, (std::array<double, 4>{3.1e10, 5.6e9, 3.0e10, 1.2e10}));
}

TEST(Scene, LambdaList) {
  const Scene s = parse_scene(edit("lambda", "lambda = [1.0, 0.5]"), "t.toml");
  EXPECT_EQ(s.dem.lambdas, (std::vector<double>{1.0, 0.5}));
}

TEST(Scene, OverridesApplyAndAreValidated) {
  const Scene s = parse_scene(kBase, "t.toml",
                              {parse_override("dem.packing=hexagonal"),
                               parse_override("dem.spacing=0.05"),
                               parse_override("dem.lambda=0.715"),
                               parse_override("dem.solver=explicit"),
                               parse_override("dem.dt_factor=0.3"),
                               parse_override("fem.degree=3"),
                               parse_override("fem.refinements=2"),
                               parse_override("material.young=2.1e11"),
                               parse_override("material.poisson=0.3")});
  EXPECT_EQ(s.dem.packing, Packing::hexagonal);
  EXPECT_DOUBLE_EQ(s.dem.spacing, 0.05);
  EXPECT_DOUBLE_EQ(s.dem.lambda(), 0.715);
  EXPECT_EQ(s.dem.solver, DemSolver::explicit_dynamics);
  EXPECT_DOUBLE_EQ(s.dem.dt_factor, 0.3);
  EXPECT_EQ(s.fem.degree, 3);
  EXPECT_EQ(s.fem.refinements, 2);
  EXPECT_DOUBLE_EQ(s.material.young, 2.1e11);
  EXPECT_DOUBLE_EQ(s.material.poisson, 0.3);
}

// Each bad scene: the message names the file (with line), the key and the reason.
struct Bad {
  const char* what;
  std::string text;
  std::vector<Override> sets;
  const char* must_contain;  // a regex the message must match
};

class BadScene : public ::testing::TestWithParam<int> {};

static std::vector<Bad> bad_cases() {
  return {
      {"missing key", edit("young", ""), {}, "^bad\\.toml(:\\d+)?: material\\.young: missing"},
      {"wrong type", edit("young", "young = \"hard\""), {},
       "^bad\\.toml:\\d+: material\\.young: expected a number, got a string"},
      {"E <= 0", edit("young", "young = -3e9"), {}, "material\\.young: must be > 0"},
      {"E = 0", edit("young", "young = 0"), {}, "material\\.young: must be > 0"},
      {"nu too large", edit("poisson", "poisson = 0.5"), {},
       "material\\.poisson: must be in \\(-1, 0\\.5\\)"},
      {"nu too small", edit("poisson", "poisson = -1.0"), {}, "material\\.poisson: must be in"},
      {"lambda <= 0", edit("lambda", "lambda = 0.0"), {}, "dem\\.lambda: must be in \\(0, 2\\]"},
      {"lambda list bad", edit("lambda", "lambda = [1.0, -0.5]"), {}, "dem\\.lambda: must be"},
      {"spacing larger than body", edit("spacing", "spacing = 1.5"), {},
       "dem\\.spacing: larger than the body"},
      {"unknown packing", edit("packing", "packing = \"voronoi\""), {},
       "dem\\.packing: unknown value \"voronoi\" \\(expected one of: square, square_centered, "
       "hexagonal\\)"},
      {"unsupported body", edit("bottom", "bottom = \"free\""), {},
       "supports: the supports leave a mechanism"},
      {"roller only", edit("bottom", "bottom = \"roller_x\""), {},
       "supports: .*translation in x"},
      {"unknown key", kBase + "[extra]\nfoo = 1\n", {}, "bad\\.toml:\\d+: extra: unknown key"},
      {"unknown nested key", edit("young", "young = 30e9\nyoungs = 3"), {},
       "material\\.youngs: unknown key"},
      {"bad --set value", kBase, {parse_override("dem.spacing=abc")},
       "^--set: dem\\.spacing: expected a number, got a string"},
      {"bad --set key", kBase, {parse_override("dem.spacng=0.1")},
       "^--set: dem\\.spacng: unknown key"},
      {"bad --set range", kBase, {parse_override("material.poisson=0.7")},
       "^--set: material\\.poisson: must be in"},
      {"not TOML", "[geometry\nwidth=", {}, "^bad\\.toml:\\d+: not valid TOML"},
      {"NaN", edit("young", "young = nan"), {}, "material\\.young: must be a finite number"},
      {"Inf", edit("spacing", "spacing = inf"), {}, "dem\\.spacing: must be a finite number"},
      {"both loads", edit("total_force", "total_force = [0.0, 1.0]\nline_load = [0.0, 1.0]"), {},
       "loads\\.top\\.(line_load|total_force): give exactly one"},
      {"load vector size", edit("total_force", "total_force = [1.0]"), {},
       "loads\\.top\\.total_force: expected 2 numbers"},
      {"no load", edit("total_force", "total_force = [0.0, 0.0]"), {},
       "loads: no edge carries a non-zero load"},
      {"empty file", "", {}, "geometry: missing"},
      {"dt_factor unstable", kBase + "dt_factor = 1.2\n", {}, "dem\\.dt_factor: must be in"},
      {"dt and dt_factor", kBase + "dt = 1e-6\ndt_factor = 0.5\n", {},
       "dem\\.dt: give dem\\.dt \\[s\\] or dem\\.dt_factor, not both"},
      {"dt <= 0", kBase + "dt = 0.0\n", {}, "dem\\.dt: must be > 0"},
      {"alpha < 0", kBase + "alpha = -1.0\n", {}, "dem\\.alpha: must be >= 0"},
      {"unknown calibration", kBase + "calibration = \"magic\"\n", {},
       "dem\\.calibration: unknown value \"magic\""},
      {"lambda a wrong word", edit("lambda", "lambda = \"auto\""), {},
       "dem\\.lambda: a number, an array of numbers, or \"calibrate\""},
      {"calibrate beside another policy",
       edit("lambda", "lambda = \"calibrate\"\ncalibration = \"section\""), {},
       "dem\\.lambda: \"calibrate\" is the column policy"},
      {"bond modulus beside the section policy",
       edit("lambda", "calibration = \"section\"\nbond_young = 5e10"), {},
       "dem\\.bond_young: dem\\.calibration = \"section\" chooses the bond modulus"},
      {"stiffness of the wrong length",
       edit("young", "young = 30e9\nstiffness = [3e10, 0.0, 3e10]"), {},
       "^bad\\.toml:\\d+: material\\.stiffness: expected 4 numbers, got 3"},
      // [1, 2, 1, 1]: C11 C22 - C12^2 = 1 - 4 < 0, e = (1, -1, 0) has energy 1 - 4 + 1 < 0.
      {"stiffness not positive definite",
       edit("young", "young = 30e9\nstiffness = [1e10, 2e10, 1e10, 1e10]"), {},
       "^bad\\.toml:\\d+: material\\.stiffness: \\[C11, C12, C22, C66\\] must be positive "
       "definite"},
      {"stiffness with a zero shear modulus",
       edit("young", "young = 30e9\nstiffness = [3e10, 0.0, 3e10, 0.0]"), {},
       "material\\.stiffness: \\[C11, C12, C22, C66\\] must be positive definite"},
      {"stiffness in plane strain",
       edit("young", "young = 30e9\nstiffness = [3e10, 0.0, 3e10, 1.2e10]"),
       {parse_override("fem.plane=strain")},
       "material\\.stiffness: is the plane-stress stiffness; fem\\.plane = \"strain\" needs"},
      {"stiffness beside a closed form",
       "analytic = \"axial\"\n" +
           edit("young", "young = 30e9\nstiffness = [3e10, 0.0, 3e10, 1.2e10]"),
       {}, "analytic: the closed form is the isotropic material's"},
      {"beta < 0", kBase + "beta = -1e-6\n", {}, "dem\\.beta: must be >= 0"},
      {"alpha and damping_ratio", kBase + "alpha = 10.0\ndamping_ratio = 0.5\n", {},
       "dem\\.damping_ratio: give dem\\.alpha or dem\\.damping_ratio, not both"},
      {"spacing not dividing", edit("spacing", "spacing = 0.3"), {}, ""},  // caught at packing
      {"particle budget", edit("spacing", "spacing = 0.0001"), {},
       "dem\\.spacing: would make about .* particles, more than dem\\.max_particles"},
      {"huge integer (found by the fuzzer)", edit("height", "height = 2666666666666666666"), {},
       "^bad\\.toml:\\d+: (supports|dem\\.spacing): "},
      {"DOF budget", kBase + "[fem]\nmax_dofs = 100\nfirst_level = 3\nrefinements = 4\n", {},
       "fem\\.max_dofs: the first FEM level would have about"},
      {"slender body", edit("width", "width = 1.0e7"), {parse_override("dem.spacing=1.0")},
       "max_dofs|max_particles"},
      {"memory budget below the DEM", kBase, {parse_override("dem.spacing=0.002"),
                                               parse_override("max_memory_mib=512")},
       "^--set: max_memory_mib: the DEM would need about .* MiB \\(about .* particles\\), more "
       "than the budget 512 MiB"},
      {"memory budget below the first FEM level",
       kBase + "[fem]\nfirst_level = 7\nrefinements = 7\n", {parse_override("max_memory_mib=300")},
       "max_memory_mib: the first FEM level would need about .* MiB"},
      {"memory budget out of range", kBase, {parse_override("max_memory_mib=10")},
       "^--set: max_memory_mib: must be"},
      {"allow_unconverged of a wrong type", kBase + "[compare]\nallow_unconverged = 1\n", {},
       "^bad\\.toml:\\d+: compare\\.allow_unconverged: expected true, false or an array of "
       "metric names, got an integer"},
      {"allow_unconverged, an empty list", kBase + "[compare]\nallow_unconverged = []\n", {},
       "compare\\.allow_unconverged: must not be empty"},
  };
}

TEST(Scene, TenAndMoreBadScenesAreRefusedClearly) {
  int refused = 0;
  for (const Bad& b : bad_cases()) {
    if (std::string(b.must_contain).empty()) continue;
    const std::string msg = error_of(b.text, b.sets);
    EXPECT_FALSE(msg.empty()) << b.what << ": was accepted";
    EXPECT_TRUE(std::regex_search(msg, std::regex(b.must_contain)))
        << b.what << ": message was \"" << msg << "\"";
    EXPECT_EQ(msg.find('\n'), std::string::npos) << b.what << ": more than one line";
    ++refused;
  }
  EXPECT_GE(refused, 10);
}

// Damping and time step keys land where the schema says; unset they stay unset (the spectral
// defaults are chosen at run time, dem/README.md).
TEST(Scene, ExplicitDampingAndStepKeys) {
  const Scene d = parse_scene(kBase, "t.toml");
  EXPECT_FALSE(d.dem.alpha || d.dem.beta || d.dem.damping_ratio || d.dem.dt);
  const Scene s = parse_scene(kBase + "alpha = 12.5\nbeta = 2e-7\ndt = 3e-6\n", "t.toml");
  EXPECT_DOUBLE_EQ(*s.dem.alpha, 12.5);
  EXPECT_DOUBLE_EQ(*s.dem.beta, 2e-7);
  EXPECT_DOUBLE_EQ(*s.dem.dt, 3e-6);
  const Scene z = parse_scene(kBase, "t.toml", {parse_override("dem.damping_ratio=0.7")});
  EXPECT_DOUBLE_EQ(*z.dem.damping_ratio, 0.7);
}

TEST(Scene, OverrideSyntax) {
  EXPECT_THROW(parse_override("dem.spacing"), InputError);
  EXPECT_THROW(parse_override("=3"), InputError);
  EXPECT_EQ(parse_override("a.b=c=d").value, "c=d");
}

// Calibration policies (cases/scene.h, Calibration; dem/README.md, "Calibration policies"):
// each chooses the bonds' lambda and modulus, and the section policy the edge bonds and the
// clamp, from the packing, the spacing and the material alone, before the scene is solved.
#pragma once

#include <string>

#include "cases/scene.h"
#include "dem/calibrate.h"

namespace bbm::dem {

// The axial column the column policy calibrates on: the paper's 1 m x 2 m column (Figure 1,
// bottom fixed, load on top) at the scene's packing, spacing, small-disc radius and bond
// tolerance; its width the multiple of the spacing nearest to 1 m, its height twice that.
Scene calibration_column(const Scene& s);

// Table 2's published lambda* by packing (the paper's column calibration at r = 0.05 m): the
// paper's policy uses it at every size with E_bond = E.
double table2_lambda(Packing k);

// The column policy's calibration: Table 1's lambdas (1.0, 0.85, 0.70, 0.50) solved on the
// column, eq. (12) fitted, lambda* = a^(-1/b) as the paper's Table 2 gives it (the root on the
// model beside it). Cached in `cache_dir` (empty: not cached) by packing, spacing, small-disc
// radius and bond tolerance: the ratio d/d_a does not depend on E.
struct ColumnCalibration {
  double lambda_fit = 0, lambda_root = 0, a = 0, b = 0, r2 = 0;
  int particles = 0;
  bool from_cache = false;
  std::string cache_file;
  std::string problem;  // a corrupt cache entry met, deleted and calibrated again
};
ColumnCalibration column_calibration(const Scene& s, const std::string& cache_dir);

// Set s.dem.lambdas, bond_young, edge_delta, clamp_holds_rotation, wall_anchors and
// calibration_note from the scene's policy. Idempotent (a resolved scene is left as it is).
void resolve_calibration(Scene& s, const std::string& cache_dir);

}  // namespace bbm::dem

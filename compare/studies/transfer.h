// The transfer table (issue 15): does a calibration chosen before the solve hold in bending,
// shear and compression at every particle size? Scenes x packings x sizes x policies -> DEM/FEM
// of the deflection, the midspan fibre stresses and the midspan moment, each against the
// converged FEM of the same body asked the same question at the same places (compare_case).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "cases/scene.h"
#include "cases/verdict.h"

namespace bbm::compare {

struct TransferRow {
  std::string scene, metric;
  Packing packing = Packing::square;
  CalibrationPolicy policy = CalibrationPolicy::paper;
  int rows = 0;  // particle rows across the depth (the column: across its width)
  double spacing = 0, lambda = 0, bond_young = 0;
  double dem = 0, fem = 0, ratio = 0;
  Verdict verdict;  // of the ratio
};

struct TransferOptions {
  std::vector<std::string> scenes;  // scene files (the table's rows)
  std::vector<Packing> packings{Packing::square, Packing::square_centered, Packing::hexagonal};
  std::vector<int> rows{5, 10, 20, 30, 40};
  std::vector<CalibrationPolicy> policies{CalibrationPolicy::paper, CalibrationPolicy::column,
                                    CalibrationPolicy::lattice, CalibrationPolicy::section};
  std::string cache_dir;  // the column policy's cache
  std::string fem_cache_dir;  // the FEM level cache (one study per body, re-asked per packing)
  // The reference's degree and what its study waits for: Q4 converges the deflection, the
  // fibre bands and the midspan moment on every scene of the table (the clamped corners and
  // the bearing plates are singular: Q2 stops at bounds of 2.5e-4 on the deep beam, and the
  // simply supported beam's window stresses do not settle in Q2). 0: the scene's own.
  int fem_degree = 4;
  // The reference's tolerance: a fifth of the smallest step the monotone rule should resolve
  // (1e-4 of the ratio), so that its error bars do not hide the turns it judges. Studies that
  // stop short of it say so (their ratios are then not gateable, and counted as such).
  double fem_tolerance = 2e-5;
  int fem_refinements = 6;  // at least this many levels may be used (the deep beam needs 6)
  bool progress = false;
};

// The deflection a scene is judged on: the cantilever's tip (uy_tip_mm), the column's top
// (uy_top_mean_mm), every other beam's midspan (uy_mid_mm).
std::string deflection_metric(const Scene& s);

std::vector<TransferRow> transfer_table(const TransferOptions& o, std::ostream* log);

// Markdown: per scene, DEM/FEM of the deflection by packing and policy against rows; then the
// summary: per policy the worst deflection ratio at 10 rows or more (scene, packing, rows), and
// whether each series is monotone; the worst fibre stress ratio.
std::string transfer_md(const std::vector<TransferRow>& rows);
std::string transfer_csv(const std::vector<TransferRow>& rows);
// An SVG chart: DEM/FEM of the deflection against rows, one panel per scene, one line per
// policy and packing.
std::string transfer_svg(const std::vector<TransferRow>& rows);
// The same chart of another quantity: "deflection", or "top" / "bottom" (the midspan fibre
// band's DEM/FEM).
std::string transfer_svg(const std::vector<TransferRow>& rows, const std::string& what);

}  // namespace bbm::compare

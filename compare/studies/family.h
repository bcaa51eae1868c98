// Singular in particle size: across a family of scenes that differ only in dem.spacing (the
// scene key `family`), a metric whose magnitude grows as the discs shrink, with changes that do
// not shrink, is flagged `singular` (never gated), as the FEM's convergence study flags a value
// that grows under mesh refinement. The paired stress extremes at a clamped corner do this: the
// window over which both methods average shrinks with the discs onto the corner singularity.
#pragma once

#include <string>
#include <vector>

#include "compare/compare.h"

namespace bbm::compare {

struct FamilyTrend {
  std::string family, metric, side;  // side: "dem", "fem" or "ratio"
  std::vector<double> spacing, value;  // by decreasing spacing
  double order = NAN;     // ln(|d1| / |d2|) / ln(s1 / s2) of the last two changes
  double exponent = NAN;  // v ~ s^exponent over the last two members (negative: grows)
  bool singular = false;
};

// Analyse every family of three or more scenes; mark the flagged metrics singular in the
// members' verdicts (DEM, FEM and ratio) and skip their gates. Returns every trend analysed.
std::vector<FamilyTrend> particle_size_families(std::vector<CaseComparison>& cases);

// Markdown table of the trends (flagged ones first).
std::string families_md(const std::vector<FamilyTrend>& trends);

}  // namespace bbm::compare

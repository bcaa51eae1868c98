// Error bars on the DEM's force and stress metrics when its solve bounds the energy norm of its
// displacement error (dem/force_bounds.h derives the bond- and particle-level bars): here they
// are carried through the same windows, bands, extremes, cuts and field errors as the metrics
// themselves (compare/fields.h, compare/compare.cc), each step a triangle inequality with the
// windows' non-negative weights or a 1-Lipschitz max, so each bar bounds its metric's error.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "compare/fields.h"
#include "dem/force_bounds.h"

namespace bbm::compare {

// Resultants the right part exerts on the left part across the cut at x = x0 (dem/section.h:
// the particles on the cut go with the nearer end; bonds and wall anchors across), about
// (x0, yc): N, V [N] and M [N m], counter-clockwise (sagging) positive, as the FEM's.
fem::Sampler::Resultants dem_section(const dem::Model& m, const dem::Result& r, double x0,
                                     double yc);

// A resultant asked across a cut: `metric` is |V| [kN] or |M| [kN m] of dem_section at x0
// about (x0, yc).
struct CutQuestion {
  std::string metric;
  double x0 = 0.0, yc = 0.0;
  bool moment = false;
};

struct DemBars {
  std::map<std::string, double> metric;          // metric name -> absolute bar, its units
  std::vector<std::array<double, 3>> field, eq10;  // per window / particle: xx, yy, txy [Pa]
};

// `window_particles`: name -> particle whose window is asked (as windowed_dem_metrics).
DemBars dem_bars(const dem::Model& m, const dem::Result& r, double energy_error,
                 const WindowedDem& w, const std::map<std::string, int>& window_particles,
                 const std::vector<CutQuestion>& cuts);

// Bars on the field errors (cmp_field_l2_rel, cmp_field_max_rel and their _eq10) from the DEM's
// side: the weighted L2 and the max norms obey the triangle inequality, so each changes by at
// most the same norm of the DEM field's bar over the FEM's norm. Keys without the cmp_ prefix.
std::map<std::string, double> field_error_bars(const DemBars& b, const WindowedDem& w,
                                               const FemFields& fem);

}  // namespace bbm::compare

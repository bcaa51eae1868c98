// The clamped-free corner in particle size (issue 14, `bbm study --failure corner`): the DEM's
// stress extreme there against the particle spacing, beside the FEM asked at the same window.
//
// Why this is the measurement. Near a clamped-free corner the continuum's stress goes as
// K r^(lambda - 1) (Williams; lambda = 0.781 for nu = 0.25, plane stress). A window of side d at
// the corner averages that field to K' d^(lambda - 1) + (regular part), so the window stress
// grows without bound as d -> 0, at the rate 2^(1 - lambda) per halving once the singular term
// dominates. The DEM's window (the coarse-grained consistent stress of the corner particle's
// cell, compare/fields.h) shrinks with the particles, so its extreme cannot converge: what can
// be asked is whether it grows at the continuum's rate, i.e. whether DEM / FEM at the same
// window tends to a constant (the ratio of the lattice's corner intensity to the continuum's).
// log2 of that ratio's change per halving is the DEM's exponent minus the FEM's.
//
// The FEM must resolve the window: uniform levels stop at cells as large as the finest windows,
// so the FEM here is Kelly-adaptive (its cells at the corner shrink with every step).
#include <cmath>

#include "cases/errors.h"
#include "compare/compare.h"
#include "compare/studies/failure.h"

namespace bbm::compare::failure {

Scene corner_block(double spacing) {
  Scene s = study_beam(2.0, 1.0, spacing);
  s.file = s.name = "corner_block";
  s.supports[static_cast<int>(Edge::right)] = SupportKind::none;
  s.analytic = AnalyticKind::none;
  s.fem.degree = 3;
  s.fem.adaptive = true;
  s.fem.refinements = 8;  // the corner cell is then below the finest window
  s.fem.refinements_given = true;
  return s;
}

DemCornerSeries dem_corner_series(const std::vector<double>& spacings) {
  DemCornerSeries c;
  c.williams = 1.0 - williams_exponent(0.25, false);
  for (double d : spacings) {
    const Scene s = corner_block(d);
    DemCornerPoint p;
    p.spacing = d;
    try {
      CompareOptions o;  // adaptive: no level cache (an adaptive mesh depends on its solutions)
      const CaseComparison r = compare_case(s, s.dem.lambdas.front(), o);
      p.particles = static_cast<long>(r.dem.model.particles.size());
      for (const PairedExtreme& e : r.extremes) {
        if (e.metric != "sx_max_mpa") continue;
        p.at = e.dem_at;
        p.dem = e.dem;
        p.fem = e.fem_at_dem;
      }
      for (const PairedExtreme& e : r.extremes_eq10)
        if (e.metric == "sx_max_mpa") p.dem_disc = e.dem, p.fem_disc = e.fem_at_dem;
      const auto v = r.fem.metrics.find("sx_max_mpa");
      if (v != r.fem.metrics.end()) p.fem_verdict = v->second.verdict;
      const auto rv = r.ratio_verdicts.find("sx_max_mpa");
      if (rv != r.ratio_verdicts.end()) p.ratio_verdict = rv->second;
      p.fem_dofs = r.fem.levels.empty() ? 0 : r.fem.levels.back().dofs;
    } catch (const Error& e) {
      p.refused = e.what();
    }
    c.points.push_back(p);
  }
  // Exponents per halving from consecutive points (NAN where a point is missing).
  const auto lg = [](double a, double b) { return a > 0 && b > 0 ? std::log2(b / a) : NAN; };
  for (size_t k = 1; k < c.points.size(); ++k) {
    const DemCornerPoint &a = c.points[k - 1], &b = c.points[k];
    const double halvings = std::log2(a.spacing / b.spacing);
    c.dem_value_exponent.push_back(lg(a.dem, b.dem) / halvings);
    c.ratio_exponent.push_back(lg(a.dem / a.fem, b.dem / b.fem) / halvings);
    c.fem_difference_exponent.push_back(NAN);
    if (k >= 2) {
      const DemCornerPoint& z = c.points[k - 2];
      c.fem_difference_exponent.back() = lg(a.fem - z.fem, b.fem - a.fem) / halvings;
    }
  }
  return c;
}

}  // namespace bbm::compare::failure

// The DEM's section resultants and their verdicts (dem/README.md, "Section resultants").
//
// A resultant is `exact` only when both its solve and its definition are (DESIGN.md,
// "Verdicts"). The definition is checked where the scene's statics fixes the cut
// (cases/cut_statics.h: a cantilever at any cut, a beam on two bearings): the DEM's free body
// must give statics to round-off. Where it does not fix it (a clamped-clamped beam's moments),
// nothing can check the definition, so the value is `converged` with a bar that covers the solve
// and the definition: the solve's own bar plus how much the resultant changes when the particles
// on the cut (dem/section.h) are given to the other side; the reason says so.
#pragma once

#include <string>
#include <vector>

#include "cases/scene.h"
#include "cases/verdict.h"
#include "dem/model.h"

namespace bbm::compare {

struct ResultantQuestion {
  std::string metric;  // v_quarter_kn, m_mid_knm, m_end_knm: |V| [kN] or |M| [kN m]
  double x = 0.0, yc = 0.0;
  bool moment = false;
};

// |V| [kN] or |M| [kN m] of the DEM's cut (compare/bars.h, dem_section).
double dem_resultant(const dem::Model& m, const dem::Result& r, const ResultantQuestion& q);

// The verdict of `value` (dem_resultant's) given its solve's verdict `solve` (absolute bar in
// the metric's units).
Verdict resultant_verdict(const Scene& s, const dem::Model& m, const dem::Result& r,
                          const ResultantQuestion& q, double value, const Verdict& solve);

}  // namespace bbm::compare

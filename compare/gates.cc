// The scene's gates applied to judged values (DESIGN.md, "Verdicts"): a gate holds only
// converged and exact values, and a value whose error bar straddles a bound cannot be judged
// (the run fails, exit 1).
#include <cmath>
#include <sstream>

#include "compare/phases.h"

namespace bbm::compare {

namespace {

// The verdict of the value the gate bounds.
Verdict gated_verdict(const Gate& g, const CaseComparison& c) {
  const auto verdict_of = [&](const std::map<std::string, Verdict>& vs) {
    const auto it = vs.find(g.metric);
    return it == vs.end() ? Verdict::with_reason(Status::undetermined, "no verdict")
                          : it->second;
  };
  if (g.on == "ratio") return verdict_of(c.ratio_verdicts);
  if (g.on == "analytic_ratio") return verdict_of(c.dem_verdicts);
  if (g.on == "fem_analytic_ratio") return verdict_of(c.fem_verdicts);
  return c.comparison.count(g.metric) ? verdict_of(c.comparison_verdicts)
                                      : verdict_of(c.dem_verdicts);
}

// Why the gate cannot be applied at all, or "" when it can. Sets `unjudged` when the user asked
// a question of a value that has no answer (the run fails).
std::string why_not_applied(const Scene& s, const Gate& g, const CaseComparison& c,
                            const CompareOptions& o, const Verdict& gv, bool& unjudged) {
  // What a gate needs: a DEM value (ratio, analytic_ratio, a comparison or DEM value), a FEM
  // value (ratio, fem_analytic_ratio, a comparison), and which solver did not run.
  const bool comparison = g.metric.rfind("field_", 0) == 0 && c.comparison_verdicts.count(g.metric);
  const bool needs_dem = g.on != "fem_analytic_ratio";
  const bool needs_fem = g.on == "ratio" || g.on == "fem_analytic_ratio" || comparison ||
                         g.metric.rfind("field_", 0) == 0;
  if (needs_dem && !o.run_dem) return "DEM not run (--only fem)";
  if (needs_fem && !c.has_fem)
    return o.run_fem ? "FEM not run (the scene sets compare.run_fem = false)"
                     : "FEM not run (--only dem)";
  // A gate's bounds are derived for one lambda (a ratio's closed form moves with it).
  if (c.lambda != s.dem.lambda()) return "gates hold at the first dem.lambda entry";
  if (c.dem.failed() && g.on != "fem_analytic_ratio")
    return "the DEM run failed (" + c.dem.displacement.reason + ")";
  if (gv.status == Status::singular) return "value flagged singular: never gated";
  if (!gv.gateable()) {
    unjudged = true;
    return std::string("value ") + status_name(gv.status) +
           (gv.reason.empty() ? "" : " (" + gv.reason + ")") + ": cannot be judged";
  }
  return "";
}

// The gated value, or "" and the reason there is none. A closed-form ratio's error estimate
// becomes relative to the form.
std::string gated_value(const Gate& g, const CaseComparison& c, double& value, Verdict& gv) {
  if (g.on == "ratio") {
    if (!c.ratios.count(g.metric)) return "no DEM/FEM ratio for this metric";
    value = c.ratios.at(g.metric);
    return "";
  }
  if (g.on == "analytic_ratio" || g.on == "fem_analytic_ratio") {
    const bool dem_side = g.on == "analytic_ratio";
    const auto a = c.analytic.find(g.metric);
    double v = NAN;
    if (dem_side && c.dem_metrics.count(g.metric)) v = c.dem_metrics.at(g.metric);
    if (!dem_side && c.has_fem && c.fem.metrics.count(g.metric))
      v = c.fem.metrics.at(g.metric).value;
    if (a == c.analytic.end() || !std::isfinite(v) || a->second == 0.0)
      return "no closed form or no value for this metric";
    value = v / a->second;
    gv.error_estimate /= std::abs(a->second);  // the value's error, relative to the form
    return "";
  }
  if (c.comparison.count(g.metric)) value = c.comparison.at(g.metric);
  else if (c.dem_metrics.count(g.metric)) value = c.dem_metrics.at(g.metric);
  else return "unknown metric";
  return "";
}

}  // namespace

GateResult judge_gate(const Scene& s, const Gate& g, const CaseComparison& c,
                      const CompareOptions& o) {
  GateResult gr;
  gr.gate = g;
  Verdict gv = gated_verdict(g, c);
  std::string why = why_not_applied(s, g, c, o, gv, gr.unjudged);
  if (why.empty()) why = gated_value(g, c, gr.value, gv);
  if (!why.empty()) {
    gr.skipped = true;
    gr.note = why;
    return gr;
  }
  // A value within +- e of the truth passes when all of [v - e, v + e] is inside the bounds
  // and fails when none of it is; otherwise its own error decides nothing: not gated.
  const double e = std::isfinite(gv.error_estimate) ? std::abs(gv.error_estimate) : 0.0;
  gr.pass = gr.value - e >= g.min && gr.value + e <= g.max;
  const bool fails = gr.value + e < g.min || gr.value - e > g.max;
  if (!gr.pass && !fails) {
    std::ostringstream w;
    w << "the value's error estimate +- " << e << " straddles a bound: cannot be judged";
    gr.skipped = true;
    gr.note = w.str();
    gr.unjudged = true;
  }
  return gr;
}

}  // namespace bbm::compare

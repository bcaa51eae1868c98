// The DEM's side of a comparison: the run, its answers at the places both solvers are asked,
// their error bars and verdicts; and the closed forms at the cuts actually used.
#include <cmath>
#include <iomanip>
#include <sstream>

#include "cases/analytic.h"
#include "compare/phases.h"

namespace bbm::compare {

dem::DemRun run_dem_side(const Scene& s, double lambda, const CompareOptions& o) {
  dem::DemRunOptions dro = o.dem;
  if (!o.out_dir.empty()) {
    dro.vtk_dir = o.out_dir;
    if (dro.vtk_prefix.empty()) dro.vtk_prefix = "dem_" + s.name;
    dro.final_vtp = false;  // compare_case writes it, with the window stress (compare/dem_vtk.h)
  }
  dem::DemRun run;
  if (o.run_dem) {
    run = dem::run_dem(s, lambda, dro);
  } else {  // --only fem: the particles still say where the questions are asked
    run.model = dem::build_model(s, lambda);
  }
  return run;
}

namespace {

// The values, by metric name: the run's own, the windowed stresses, the displacements at the
// probes and the resultants across the cuts.
std::map<std::string, double> dem_values(const dem::DemRun& run, const Places& at) {
  const dem::Result& r = run.result;
  const Probes& pr = at.probes;
  std::map<std::string, double> out;
  for (const char* k : {"uy_max_mm", "ux_max_mm", "uy_top_mean_mm", "bonds_broken",
                        "bond_sigma_max_mpa", "bond_sigma_min_mpa", "bond_tau_max_mpa"})
    if (r.metrics.count(k)) out[k] = r.metrics.at(k);
  windowed_dem_metrics(at.windows, out, at.fibres);
  out["uy_mid_mm"] = r.u[3 * pr.mid + 1] * 1e3;
  out["uy_tip_mm"] = r.u[3 * pr.tip + 1] * 1e3;
  for (const ResultantQuestion& q : resultant_questions(pr))
    out[q.metric] = dem_resultant(run.model, r, q);
  return out;
}

// The verdict of one value: the run's (displacement or force), with the energy-norm bar where
// there is one, and the round-off of a direct solve in the value's own unit.
Verdict dem_verdict(const dem::DemRun& run, const std::optional<DemBars>& bars,
                    const std::string& k, double v) {
  const bool disp = unit_of(k) == "_mm";
  Verdict vd = disp ? run.displacement : run.force;
  if (!disp && bars) {
    const auto it = bars->metric.find(k);
    if (it == bars->metric.end() || !std::isfinite(it->second)) {
      vd = Verdict::with_reason(Status::undetermined,
                                "no error bar is derived for this metric from the energy norm");
    } else {
      vd.error_estimate = it->second;
      std::ostringstream why;
      why << std::setprecision(3)
          << (run.explicit_details ? "explicit run" : "iterative static solve")
          << ": bar from its energy-norm error " << run.energy_error
          << " J^1/2 through each bond's stiffness (dem/force_bounds.h)";
      vd.reason = why.str();
    }
  }
  if (vd.status == Status::converged && disp) vd.error_estimate *= 1e3;  // m -> mm
  if (vd.status == Status::exact) {
    // A static solve (dem/run.cc): the largest translation's round-off in m, and a relative
    // round-off for forces and stresses (linear in u, first order).
    vd.error_estimate = disp ? vd.error_estimate * 1e3 : vd.error_estimate * std::abs(v);
  }
  return vd;
}

}  // namespace

DemAnswers answer_dem(const Scene& s, const dem::DemRun& run, const Places& at) {
  DemAnswers a;
  // None from a run that became unstable: its state is not finite.
  if (at.dem_answered) a.metrics = dem_values(run, at);
  // An iterative static solve or a converged explicit run bounds ||u - u*||_K: every force and
  // stress metric gets its own bar.
  if (at.dem_answered && std::isfinite(run.energy_error) && run.force.gateable()) {
    std::vector<CutQuestion> cuts;
    for (const ResultantQuestion& q : resultant_questions(at.probes))
      cuts.push_back({q.metric, q.x, q.yc, q.moment});
    a.bars = dem_bars(run.model, run.result, run.energy_error, at.windows, at.fibres, cuts);
  }
  for (const auto& [k, v] : a.metrics) a.verdicts[k] = dem_verdict(run, a.bars, k, v);
  // A resultant is exact only when its definition is too: checked against the cut's statics
  // where the scene fixes it, else the bar covers the definition (compare/resultants.h).
  if (at.dem_answered)
    for (const ResultantQuestion& q : resultant_questions(at.probes))
      if (a.verdicts.count(q.metric))
        a.verdicts[q.metric] = resultant_verdict(s, run.model, run.result, q,
                                                 a.metrics.at(q.metric), a.verdicts.at(q.metric));
  return a;
}

std::map<std::string, double> closed_forms(const Scene& s, const Probes& pr) {
  std::map<std::string, double> a = analytic_metrics(s);
  double v = 0, mm = 0;
  if (analytic_section(s, pr.cut_quarter, v, mm)) a["v_quarter_kn"] = v;
  if (analytic_section(s, pr.cut_mid, v, mm)) a["m_mid_knm"] = mm;
  if (analytic_section(s, pr.cut_end, v, mm)) a["m_end_knm"] = mm;
  if (s.analytic == AnalyticKind::cantilever_end_load) a.erase("uy_tip_eb_mm");
  return a;
}

}  // namespace bbm::compare

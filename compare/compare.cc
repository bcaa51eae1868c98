#include "compare/compare.h"
#include "compare/failure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "cases/analytic.h"
#include "compare/bars.h"
#include "compare/fields.h"
#include "cases/supports.h"
#include "compare/report.h"
#include "compare/resultants.h"
#include "compare/requirements.h"
#include "dem/vtk_output.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

namespace fs = std::filesystem;

const std::vector<std::string>& paired_metric_names() {
  static const std::vector<std::string> names{
      "uy_max_mm",     "sx_max_mpa",        "sx_min_mpa",     "txy_abs_mpa",
      "sy_max_mpa",    "sy_min_mpa",
      "uy_mid_mm",     "uy_top_mean_mm",    "sx_mid_bottom_mpa", "sx_mid_top_mpa",
      "uy_tip_mm",     "v_quarter_kn",      "m_mid_knm",      "m_end_knm",
      "sx_mid_bottom_band_mpa", "sx_mid_top_band_mpa"};
  return names;
}

std::vector<std::string> scene_metrics(const Scene& s) {
  std::vector<std::string> m = s.compare.metrics;
  if (m.empty()) {
    switch (s.analytic) {
      case AnalyticKind::axial:
        m = {"uy_max_mm", "uy_top_mean_mm", "uy_mid_mm", "sy_min_mpa", "sy_max_mpa"};
        break;
      case AnalyticKind::cantilever_end_load:
        m = {"uy_max_mm", "sx_max_mpa", "sx_min_mpa", "txy_abs_mpa", "uy_tip_mm",
             "uy_mid_mm", "v_quarter_kn", "m_mid_knm", "m_end_knm"};
        break;
      case AnalyticKind::simply_supported:  // no m_end_knm: a cut through a plate's reactions
        m = {"uy_max_mm", "sx_max_mpa", "sx_min_mpa", "txy_abs_mpa", "uy_mid_mm",
             "sx_mid_bottom_mpa", "sx_mid_top_mpa", "v_quarter_kn", "m_mid_knm"};
        break;
      default:
        m = {"uy_max_mm",      "sx_max_mpa",   "sx_min_mpa", "txy_abs_mpa",
             "uy_mid_mm",      "sx_mid_bottom_mpa", "sx_mid_top_mpa", "v_quarter_kn",
             "m_mid_knm",      "m_end_knm"};
    }
  }
  const auto& all = paired_metric_names();
  for (const auto& k : m)
    if (std::find(all.begin(), all.end(), k) == all.end())
      throw InputError(s.file, "compare.metrics", "unknown metric \"" + k + "\"");
  for (const auto& k : s.compare.allow_unconverged_metrics)
    if (std::find(m.begin(), m.end(), k) == m.end())
      throw InputError(s.file, "compare.allow_unconverged",
                       "\"" + k + "\" is not a compared metric of this scene");
  for (const auto& k : s.compare.require)
    if (std::find(all.begin(), all.end(), k) == all.end())
      throw InputError(s.file, "compare.require", "unknown metric \"" + k + "\"");
    else if (std::find(m.begin(), m.end(), k) == m.end())
      throw InputError(s.file, "compare.require",
                       "\"" + k + "\" is not a compared metric of this scene (compare.metrics)");
  return m;
}

bool CaseComparison::gates_pass() const {
  for (const auto& g : gates)
    if (g.unjudged || (!g.skipped && !g.pass)) return false;
  return true;
}

namespace {

// "_mm", "_mpa", "_kn", "_knm": the unit suffix of a metric name.
std::string unit_of(const std::string& k) { return k.substr(k.rfind('_')); }

// The places the questions are asked, fixed by the DEM packing so both solvers answer at the
// same particles and cuts.
struct Probes {
  int mid = 0, mid_bottom = 0, mid_top = 0, tip = 0;
  std::vector<int> top;
  double cut_quarter = 0, cut_mid = 0, cut_end = 0, yc = 0;
};

int nearest(const dem::Particles& p, double x, double y, bool big_only) {
  int best = 0;
  double d = std::numeric_limits<double>::infinity();
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  for (int k = 0; k < p.size(); ++k) {
    if (big_only && p.r[k] < 0.999 * rmax) continue;
    const double e = std::hypot(p.x[k] - x, p.y[k] - y);
    if (e < d - 1e-12) {
      d = e;
      best = k;
    }
  }
  return best;
}

Probes probes(const Scene& s, const dem::Particles& p) {
  Probes pr;
  const double W = s.geometry.width, H = s.geometry.height, sp = s.dem.spacing;
  pr.mid = nearest(p, 0.5 * W, 0.5 * H, false);
  pr.mid_bottom = nearest(p, 0.5 * W, 0.0, true);
  pr.mid_top = nearest(p, 0.5 * W, H, true);
  pr.tip = nearest(p, W, 0.5 * H, false);
  pr.top = p.on(Edge::top);
  // Sections are cut where two top-edge particles' tributary lengths meet: the DEM lumps the
  // load of [x_k - s/2, x_k + s/2] at x_k, and only at those boundaries do its lumped loads and
  // the continuous load give the same shear and moment. The FEM is asked at the boundary, the
  // DEM at the same cut (particles exactly on it, such as mesh 2's centre discs and the
  // hexagonal odd rows, go with the nearer end: dem/section.h).
  std::vector<double> bounds;
  for (size_t k = 0; k + 1 < pr.top.size(); ++k)
    bounds.push_back(0.5 * (p.x[pr.top[k]] + p.x[pr.top[k + 1]]));
  auto boundary_near = [&](double target) {
    double best = target;
    double d = INFINITY;
    for (double b : bounds)
      if (std::abs(b - target) < d - 1e-12) {
        d = std::abs(b - target);
        best = b;
      }
    return best;
  };
  pr.cut_quarter = boundary_near(0.25 * W);
  pr.cut_mid = boundary_near(0.5 * W);
  pr.cut_end = bounds.empty() ? 0.5 * sp : bounds.front();
  pr.yc = 0.5 * H;
  return pr;
}

// The DEM is asked at the FEM's cuts: the cut's rule (dem/section.h) moves the split off any
// particle centre on it, and the moment is taken about the same point as the FEM's.
std::vector<ResultantQuestion> resultant_questions(const Probes& pr) {
  return {{"v_quarter_kn", pr.cut_quarter, pr.yc, false},
          {"m_mid_knm", pr.cut_mid, pr.yc, true},
          {"m_end_knm", pr.cut_end, pr.yc, true}};
}

// fem.degree = "auto": the degree whose convergence study reaches fem.tolerance (on every
// metric of fem.converge_on, the study's own stop rule) at the least cost, the cost being the
// wall time of the study's level solves (with the FEM cache, those of the solves that made the
// cached levels, so a rerun chooses the same). Ties go to the lower degree. When none reaches
// the tolerance, the one whose stop metrics have the smallest largest relative error estimate.
int choose_degree(const Scene& s, const fem::SolveOptions& fo,
                  const std::function<fem::Study(const fem::SolveOptions&)>& study,
                  std::string& why) {
  struct Trial {
    int degree;
    bool reached;
    double cost, worst;
    long dofs;
    size_t levels;
  };
  std::vector<Trial> trials;
  for (int p = 1; p <= 4; ++p) {
    fem::SolveOptions so = fo;
    so.degree = p;
    so.vtu_path.clear();
    const fem::Study st = study(so);
    double cost = 0, worst = 0;
    for (const auto& l : st.levels) cost += l.wall_s;
    for (const std::string& k : st.gated) {  // the metrics the stop rule waited for
      const auto it = st.metrics.find(k);
      if (it == st.metrics.end()) continue;
      const Verdict v = it->second.verdict;
      if (v.status == Status::singular) continue;
      const double rel = v.gateable() && it->second.value != 0.0
                             ? std::abs(v.error_estimate / it->second.value)
                             : INFINITY;
      worst = std::max(worst, rel);
    }
    trials.push_back({p, st.reached_tolerance, cost, worst, st.finest.dofs, st.levels.size()});
  }
  const Trial* best = nullptr;
  for (const Trial& t : trials)
    if (t.reached && (!best || t.cost < best->cost)) best = &t;
  const bool reached = best != nullptr;
  if (!best)
    for (const Trial& t : trials)
      if (!best || t.worst < best->worst) best = &t;
  std::ostringstream w;
  w << "fem.degree = auto: Q" << best->degree << ", "
    << (reached ? "the cheapest degree that reaches fem.tolerance"
                : "no degree reaches fem.tolerance; the one with the smallest error estimate")
    << " (" << std::setprecision(2) << s.fem.tolerance << " on";
  for (const std::string& k : s.fem.converge_on) w << " " << k;
  w << "); trials:";
  for (const Trial& t : trials)
    w << " Q" << t.degree << " " << (t.reached ? "reached" : "not reached") << " in "
      << t.levels << " levels, " << t.dofs << " DOFs, " << std::setprecision(3) << t.cost * 1e3
      << " ms of level solves, estimate " << std::setprecision(2) << t.worst << ";";
  why = w.str();
  why.pop_back();
  return best->degree;
}

}  // namespace

namespace {

// One FEM level's answers to the compared questions, asked at the particles, windows and cuts
// of the DEM model `m`: displacements at the particles' centres, the stresses averaged over
// the same windows (and, for eq. (10), the same discs), resultants across the same cuts. Each
// answer says what kind of quantity it is, so the convergence analysis judges it by its own
// rules (fem_reference/convergence.cc): window and disc averages are integrable (never
// singular), the field_* extremes over the body are not.
fem::LevelAnswers ask_fem(const Scene& s, const dem::Model& m, const Probes& pr,
                          const WindowedDem& wd, const std::map<std::string, int>& fibres,
                          const fem::Sampler& smp, FemFields& fields) {
  const dem::Particles& p = m.particles;
  fem::LevelAnswers ans;
  auto& q = ans.values;
  const fem::LevelAnswers field = fem::standard_answers(s, smp);
  for (const auto& [k, v] : field.values) q["field_" + k] = v;
  for (const auto& [k, w] : field.where) ans.where["field_" + k] = w;
  double uy = 0, top = 0;
  for (int k = 0; k < p.size(); ++k)
    uy = std::max(uy, std::abs(smp.displacement(p.x[k], p.y[k])[1]));
  for (int k : pr.top) top += smp.displacement(p.x[k], p.y[k])[1];
  if (!pr.top.empty()) top /= static_cast<double>(pr.top.size());
  q["uy_max_mm"] = uy * 1e3;
  q["uy_mid_mm"] = smp.displacement(p.x[pr.mid], p.y[pr.mid])[1] * 1e3;
  q["uy_top_mean_mm"] = top * 1e3;
  q["uy_tip_mm"] = smp.displacement(p.x[pr.tip], p.y[pr.tip])[1] * 1e3;
  // Resultants from the weak-form identity where the cut allows it (fem_reference/
  // questions.cc): it converges at the rate of the energy, the line integral does not.
  q["v_quarter_kn"] = std::abs(fem::section(s, smp, pr.cut_quarter).V) * 1e-3;
  q["m_mid_knm"] = std::abs(fem::section(s, smp, pr.cut_mid).M) * 1e-3;
  q["m_end_knm"] = std::abs(fem::section(s, smp, pr.cut_end).M) * 1e-3;
  windowed_fem_metrics(wd, m, smp, fibres, q, fields);
  for (const auto& [k, v] : q)
    if (k.rfind("field_", 0) != 0 && fem::default_metric_kind(k) != fem::MetricKind::displacement &&
        fem::default_metric_kind(k) != fem::MetricKind::resultant)
      ans.kind[k] = fem::MetricKind::stress_average;
  return ans;
}

std::map<std::string, int> fibre_particles(const Probes& pr) {
  return {{"sx_mid_bottom_mpa", pr.mid_bottom}, {"sx_mid_top_mpa", pr.mid_top}};
}

// The fibre bands at the same particles (compare/fields.h, fibre_band).
std::map<std::string, int> fibre_band_particles(const Probes& pr) {
  return {{"sx_mid_bottom_band_mpa", pr.mid_bottom}, {"sx_mid_top_band_mpa", pr.mid_top}};
}

}  // namespace

fem::MetricFn fem_questions(const Scene& s, const dem::Model& m) {
  // The windows depend on the packing only; the questions that compare with a DEM answer
  // (cmp_*, fem_at_dem_*) are not asked without one.
  const Probes pr = probes(s, m.particles);
  auto wd = std::make_shared<WindowedDem>(windowed_dem(s, m, nullptr, fibre_band_particles(pr)));
  return [s, &m, pr, wd](const fem::Sampler& smp) {
    FemFields fields;
    return ask_fem(s, m, pr, *wd, fibre_particles(pr), smp, fields);
  };
}

CaseComparison compare_case(const Scene& s, double lambda, const CompareOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseComparison c;
  c.scene = s;
  c.lambda = lambda;
  c.asked = scene_metrics(s);
  dem::DemRunOptions dro = o.dem;
  if (!o.out_dir.empty()) {
    dro.vtk_dir = o.out_dir;
    if (dro.vtk_prefix.empty()) dro.vtk_prefix = "dem_" + s.name;
  }
  c.ran_dem = o.run_dem;
  if (o.run_dem) {
    c.dem = dem::run_dem(s, lambda, dro);
  } else {  // --only fem: the particles still say where the questions are asked
    c.dem.model = dem::build_model(s, lambda);
  }
  c.files = c.dem.files;
  c.warnings = s.warnings;  // keys nothing uses (cases/scene.cc)
  c.warnings.insert(c.warnings.end(), c.dem.warnings.begin(), c.dem.warnings.end());
  if (o.run_fem)  // Q1 in bending, volumetric locking (compare/failure_warnings.cc)
    for (const std::string& w : failure::fem_warnings(s)) c.warnings.push_back(w);
  const dem::Model& m = c.dem.model;
  const dem::Result& r = c.dem.result;
  const dem::Particles& p = m.particles;
  const Probes pr = probes(s, p);

  // The DEM's answers (none from a run that became unstable: its state is not finite).
  // Stresses: the consistent stress coarse-grained over windows of the packing's cell, and
  // eq. (10) as printed per particle (the *_eq10_* names).
  const bool dem_answers = o.run_dem && !r.stress.xx.empty();
  const std::map<std::string, int> fibres = fibre_particles(pr);
  // The windows depend on the packing only (a run with --only fem asks the FEM on them too).
  const WindowedDem wd =
      windowed_dem(s, m, dem_answers ? &r : nullptr, fibre_band_particles(pr));
  if (dem_answers) {
    for (const char* k : {"uy_max_mm", "ux_max_mm", "uy_top_mean_mm", "bonds_broken",
                          "bond_sigma_max_mpa", "bond_sigma_min_mpa", "bond_tau_max_mpa"})
      if (r.metrics.count(k)) c.dem_metrics[k] = r.metrics.at(k);
    windowed_dem_metrics(wd, c.dem_metrics, fibres);
    c.dem_metrics["uy_mid_mm"] = r.u[3 * pr.mid + 1] * 1e3;
    c.dem_metrics["uy_tip_mm"] = r.u[3 * pr.tip + 1] * 1e3;
    for (const ResultantQuestion& q : resultant_questions(pr))
      c.dem_metrics[q.metric] = dem_resultant(m, r, q);
  }
  // An iterative static solve or a converged explicit run bounds ||u - u*||_K: every force and
  // stress metric gets its own bar.
  std::optional<DemBars> bars;
  if (dem_answers && std::isfinite(c.dem.energy_error) && c.dem.force.gateable()) {
    std::vector<CutQuestion> cuts;
    for (const ResultantQuestion& q : resultant_questions(pr))
      cuts.push_back({q.metric, q.x, q.yc, q.moment});
    bars = dem_bars(m, r, c.dem.energy_error, wd, fibres, cuts);
  }
  for (const auto& [k, v] : c.dem_metrics) {
    const bool disp = unit_of(k) == "_mm";
    Verdict vd = disp ? c.dem.displacement : c.dem.force;
    if (!disp && bars) {
      const auto it = bars->metric.find(k);
      if (it == bars->metric.end() || !std::isfinite(it->second)) {
        vd = Verdict::with_reason(Status::undetermined,
                                  "no error bar is derived for this metric from the energy norm");
      } else {
        vd.error_estimate = it->second;
        std::ostringstream why;
        why << std::setprecision(3)
            << (c.dem.explicit_details ? "explicit run" : "iterative static solve")
            << ": bar from its energy-norm error " << c.dem.energy_error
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
    c.dem_verdicts[k] = vd;
  }
  // A resultant is exact only when its definition is too: checked against the cut's statics
  // where the scene fixes it, else the bar covers the definition (compare/resultants.h).
  if (dem_answers)
    for (const ResultantQuestion& q : resultant_questions(pr))
      if (c.dem_verdicts.count(q.metric))
        c.dem_verdicts[q.metric] = resultant_verdict(s, m, r, q, c.dem_metrics.at(q.metric),
                                                     c.dem_verdicts.at(q.metric));
  c.analytic = analytic_metrics(s);
  {  // Closed-form resultants at the cuts actually used.
    double v = 0, mm = 0;
    if (analytic_section(s, pr.cut_quarter, v, mm)) c.analytic["v_quarter_kn"] = v;
    if (analytic_section(s, pr.cut_mid, v, mm)) c.analytic["m_mid_knm"] = mm;
    if (analytic_section(s, pr.cut_end, v, mm)) c.analytic["m_end_knm"] = mm;
    if (s.analytic == AnalyticKind::cantilever_end_load) c.analytic.erase("uy_tip_eb_mm");
  }

  if (o.run_fem && s.compare.run_fem) {
    c.has_fem = true;
    // The same questions, asked of every FEM level: displacements at the particles' centres,
    // the stresses averaged over the same windows (and, for eq. (10), the same discs),
    // resultants across the same cuts.
    FemFields fields;
    // Each answer says what kind of quantity it is, so the convergence analysis judges it by
    // its own rules (fem_reference/convergence.cc): window and disc averages are integrable
    // (never singular), the field_* extremes over the body are not.
    auto questions = [&](const fem::Sampler& smp) {
      return ask_fem(s, m, pr, wd, fibres, smp, fields);
    };
    fem::SolveOptions fo;
    fo.degree = s.fem.degree;
    fo.plane_strain = s.fem.plane_strain;
    fo.adaptive = s.fem.adaptive;
    fo.direct_solver = s.fem.solver;
    // Past fem.refinements' default depth the study refines for the required metrics only.
    fo.required = required_metrics(s, c.asked);
    if (!o.out_dir.empty()) fo.vtu_path = (fs::path(o.out_dir) / ("fem_" + s.name + ".vtu")).string();
    // Default: wait for every compared metric (window and disc averages, resultants); a
    // singular one settles the study too (fem_reference/study.cc), so none is compared at a
    // level whose own change says it has not converged.
    const std::vector<std::string>& on = s.fem.converge_on.empty() ? c.asked : s.fem.converge_on;
    const std::set<std::string> stop(on.begin(), on.end());
    if (o.fem_study) {  // a lambda series: the FEM does not depend on lambda, solved once
      c.fem = *o.fem_study;
      // But the questions that compare with this lambda's DEM do: asked again, of the finest
      // level only, so they carry no error estimate (undetermined, never gated).
      std::map<std::string, double> q;
      windowed_fem_metrics(wd, m, c.fem.finest.sampler, fibres, q, fields);
      for (auto& [k, fm] : c.fem.metrics)
        if ((k.rfind("cmp_", 0) == 0 || k.rfind("fem_at_dem_", 0) == 0) && q.count(k)) {
          fm = fem::ConvergedMetric{};
          fm.value = q.at(k);
          fm.verdict = Verdict::with_reason(
              Status::undetermined, "asked again of the finest level only (a lambda series "
                                    "reuses the FEM study): no convergence evidence");
        }
    } else {
      const auto study = [&](const fem::SolveOptions& so) {
        std::unique_ptr<fem::LevelCache> cache;
        if (!o.fem_cache_dir.empty() && fem::stack::size() == 1)
          cache = std::make_unique<fem::LevelCache>(o.fem_cache_dir, fem::continuum_key(s, so));
        fem::Study st = fem::stack::converge(s, so, questions, stop, s.fem.first_level, cache.get());
        c.warnings.insert(c.warnings.end(), st.warnings.begin(), st.warnings.end());
        return st;
      };
      if (s.fem.degree_auto) {
        fo.degree = choose_degree(s, fo, study, c.fem_degree_choice);
        c.scene.fem.degree = fo.degree;
      }
      c.fem = study(fo);
      c.files.insert(c.files.end(), c.fem.files.begin(), c.fem.files.end());
    }
    // DEM / FEM, for the quantities this scene actually carries: a ratio of two round-off
    // values (a moment in a column, a deflection at a support) says nothing, so a metric whose
    // FEM value is below 1e-3 of the largest of its unit is left out.
    std::map<std::string, double> scale;
    const auto unit = unit_of;
    for (const std::string& k : c.asked)
      if (c.fem.metrics.count(k))
        scale[unit(k)] = std::max(scale[unit(k)], std::abs(c.fem.metrics.at(k).value));
    std::vector<std::string> ratio_names = c.asked;
    for (const ExtremeSpec& e : extreme_specs())
      if (std::find(c.asked.begin(), c.asked.end(), e.metric) != c.asked.end())
        ratio_names.push_back(eq10_name(e.metric));
    for (const std::string& k : ratio_names) {
      const auto it = c.fem.metrics.find(k);
      if (it == c.fem.metrics.end() || !c.dem_metrics.count(k)) continue;
      if (std::abs(it->second.value) > 1e-3 * scale[unit(k)])
        c.ratios[k] = c.dem_metrics.at(k) / it->second.value;
    }
    // The FEM's verdicts are the study's (fem_reference/convergence.cc); a ratio carries the
    // weaker of its two sides' (verdict.h).
    // A resultant the scene's statics fixes (a cantilever's V and M at any cut, the symmetric
    // fixed beam's V at the quarter) is exact when the FEM's value lies within its round-off
    // bound of statics: the weak-form cut is discrete equilibrium. (The study alone only says
    // "converged to round-off": it cannot tell that from an error hidden below the floor.)
    for (auto& [k, fm] : c.fem.metrics) {
      const auto a = c.analytic.find(k);
      const bool fixed = (s.analytic == AnalyticKind::cantilever_end_load &&
                          (k == "v_quarter_kn" || k == "m_mid_knm" || k == "m_end_knm")) ||
                         (s.analytic == AnalyticKind::fixed_beam_uniform && k == "v_quarter_kn");
      if (fixed && a != c.analytic.end() && fm.verdict.status == Status::converged &&
          std::abs(fm.value - a->second) <= fm.verdict.error_estimate) {
        fm.verdict.status = Status::exact;
        std::ostringstream why;
        why << std::setprecision(3) << "exact by statics: within the round-off bound "
            << fm.verdict.error_estimate << " of " << std::setprecision(10) << a->second
            << " (the weak-form cut is discrete equilibrium); " << fm.verdict.reason;
        fm.verdict.reason = why.str();
      }
      c.fem_verdicts[k] = fm.verdict;
    }
    for (const auto& [k, v] : c.ratios)
      c.ratio_verdicts[k] = ratio_verdict(c.dem_metrics.at(k), c.dem_verdicts.at(k),
                                          c.fem.metrics.at(k).value, c.fem_verdicts.at(k));

    // Field errors (computed on every level, so they carry the FEM study's estimate) and the
    // paired extremes with their places, on the finest level.
    const Verdict& dv = c.dem.force;
    const std::map<std::string, double> field_bars =
        bars ? field_error_bars(*bars, wd, fields) : std::map<std::string, double>{};
    for (const char* k : {"field_l2_rel", "field_max_rel", "field_l2_rel_eq10",
                          "field_max_rel_eq10"}) {
      const auto it = c.fem.metrics.find(std::string("cmp_") + k);
      if (it == c.fem.metrics.end() || !std::isfinite(it->second.value)) continue;
      c.comparison[k] = it->second.value;
      Verdict v = status_rank(dv.status) >= status_rank(c.fem_verdicts.at(it->first).status)
                      ? dv
                      : c.fem_verdicts.at(it->first);
      if (v.gateable()) {
        v.error_estimate = c.fem_verdicts.at(it->first).error_estimate;
        if (bars) {  // the DEM's own bar on the field error adds (triangle inequality)
          const auto b = field_bars.find(k);
          if (b == field_bars.end() || !std::isfinite(b->second))
            v = Verdict::with_reason(Status::undetermined,
                                     "no error bar is derived for this field error from the "
                                     "energy norm");
          else
            v.error_estimate += b->second;
        }
      }
      c.comparison_verdicts[k] = v;
    }
    if (dem_answers) {
      int used = 0;
      for (char u : wd.compared) used += u;
      c.comparison["windows_compared"] = used;
      for (const bool eq10 : {false, true}) {
        auto& out = eq10 ? c.extremes_eq10 : c.extremes;
        out = paired_extremes(wd, m, fields, eq10, 1e-6);
        for (const PairedExtreme& e : out) {
          if (c.dem_verdicts.count(e.metric)) c.dem_verdicts[e.metric].location = e.dem_at;
          if (c.fem_verdicts.count(e.metric)) c.fem_verdicts[e.metric].location = e.fem_at;
          if (c.ratio_verdicts.count(e.metric)) c.ratio_verdicts[e.metric].location = e.dem_at;
        }
      }
    }
    // The ParaView bundle of the gated lambda: the DEM's final state and the FEM field (under
    // MPI every rank's piece, listed in one multi-piece block: ParaView cannot read a .pvtu
    // inside a .vtm).
    if (!o.out_dir.empty() && fem::stack::rank() == 0 && !c.fem.files.empty() &&
        lambda == s.dem.lambda()) {
      std::vector<VtmBlock> blocks;
      if (!c.dem.files.empty())
        blocks.push_back({"dem", {fs::path(c.dem.files.back()).filename().string()}});
      const std::string stem = fs::path(c.fem.files.front()).stem().string();
      VtmBlock fem{"fem", {}};
      if (c.fem.finest.ranks > 1) {
        const std::string base = stem.substr(0, stem.rfind('_'));
        for (int rank = 0; rank < c.fem.finest.ranks; ++rank)
          fem.files.push_back(base + "_" + std::to_string(rank) + ".vtu");
      } else {
        fem.files.push_back(fs::path(c.fem.files.front()).filename().string());
      }
      blocks.push_back(fem);
      const std::string vtm = (fs::path(o.out_dir) / (s.name + ".vtm")).string();
      write_vtm(vtm, blocks);
      c.files.push_back(vtm);
    }
  }

  // Gates.
  for (const Gate& g : s.gates) {
    GateResult gr;
    gr.gate = g;
    auto missing = [&](const std::string& why) {
      gr.skipped = true;
      gr.note = why;
    };
    // The verdict of the value the gate bounds: gates hold only converged and exact values.
    const auto verdict_of = [&](const std::map<std::string, Verdict>& vs) {
      const auto it = vs.find(g.metric);
      return it == vs.end() ? Verdict::with_reason(Status::undetermined, "no verdict")
                            : it->second;
    };
    Verdict gv;
    if (g.on == "ratio") gv = verdict_of(c.ratio_verdicts);
    else if (g.on == "analytic_ratio") gv = verdict_of(c.dem_verdicts);
    else if (g.on == "fem_analytic_ratio") gv = verdict_of(c.fem_verdicts);
    else gv = c.comparison.count(g.metric) ? verdict_of(c.comparison_verdicts)
                                           : verdict_of(c.dem_verdicts);
    // What a gate needs: a DEM value (ratio, analytic_ratio, a comparison or DEM value), a FEM
    // value (ratio, fem_analytic_ratio, a comparison), and which solver did not run.
    const bool comparison = g.metric.rfind("field_", 0) == 0 && c.comparison_verdicts.count(g.metric);
    const bool needs_dem = g.on != "fem_analytic_ratio";
    const bool needs_fem = g.on == "ratio" || g.on == "fem_analytic_ratio" || comparison ||
                           g.metric.rfind("field_", 0) == 0;
    if (needs_dem && !o.run_dem) {
      missing("DEM not run (--only fem)");
    } else if (needs_fem && !c.has_fem) {
      missing(o.run_fem ? "FEM not run (the scene sets compare.run_fem = false)"
                        : "FEM not run (--only dem)");
    } else if (lambda != s.dem.lambda()) {
      // A gate's bounds are derived for one lambda (a ratio's closed form moves with it).
      missing("gates hold at the first dem.lambda entry");
    } else if (c.dem.failed() && g.on != "fem_analytic_ratio") {
      missing("the DEM run failed (" + c.dem.displacement.reason + ")");
    } else if (gv.status == Status::singular) {
      missing("value flagged singular: never gated");
    } else if (!gv.gateable()) {
      // The user asked a question of this value and it has no answer: the run fails (exit 1).
      missing(std::string("value ") + status_name(gv.status) +
              (gv.reason.empty() ? "" : " (" + gv.reason + ")") + ": cannot be judged");
      gr.unjudged = true;
    } else if (g.on == "ratio") {
      if (c.ratios.count(g.metric))
        gr.value = c.ratios.at(g.metric);
      else
        missing("no DEM/FEM ratio for this metric");
    } else if (g.on == "analytic_ratio" || g.on == "fem_analytic_ratio") {
      const bool dem_side = g.on == "analytic_ratio";
      const auto a = c.analytic.find(g.metric);
      double v = NAN;
      if (dem_side && c.dem_metrics.count(g.metric)) v = c.dem_metrics.at(g.metric);
      if (!dem_side && c.has_fem && c.fem.metrics.count(g.metric))
        v = c.fem.metrics.at(g.metric).value;
      if (a == c.analytic.end() || !std::isfinite(v) || a->second == 0.0) {
        missing("no closed form or no value for this metric");
      } else {
        gr.value = v / a->second;
        gv.error_estimate /= std::abs(a->second);  // the value's error, relative to the form
      }
    } else {  // value
      if (c.comparison.count(g.metric))
        gr.value = c.comparison.at(g.metric);
      else if (c.dem_metrics.count(g.metric))
        gr.value = c.dem_metrics.at(g.metric);
      else
        missing("unknown metric");
    }
    // A value within +- e of the truth passes when all of [v - e, v + e] is inside the bounds
    // and fails when none of it is; otherwise its own error decides nothing: not gated.
    const double e = std::isfinite(gv.error_estimate) ? std::abs(gv.error_estimate) : 0.0;
    if (!gr.skipped) {
      gr.pass = gr.value - e >= g.min && gr.value + e <= g.max;
      const bool fails = gr.value + e < g.min || gr.value - e > g.max;
      if (!gr.pass && !fails) {
        std::ostringstream why;
        why << "the value's error estimate +- " << e << " straddles a bound: cannot be judged";
        missing(why.str());
        gr.unjudged = true;
      }
    }
    c.gates.push_back(gr);
  }
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

nlohmann::json case_json(const CaseComparison& c) {
  const Scene& s = c.scene;
  nlohmann::json j = dem_result_json(s, c.lambda, c.dem);
  j["dem"]["metrics"] = nlohmann::json::object();
  for (const auto& [k, v] : c.dem_metrics) j["dem"]["metrics"][k] = finite_or_null(v);
  nlohmann::json dv = nlohmann::json::object();
  for (const auto& [k, v] : c.dem_verdicts) dv[k] = verdict_json(v);
  j["dem"]["verdicts"] = dv;
  if (!c.ran_dem) j["dem"] = nullptr;  // --only fem
  if (c.has_fem) {
    j["fem"] = fem_study_json(c.scene, c.fem);
    if (!c.fem_degree_choice.empty()) j["fem"]["degree_choice"] = c.fem_degree_choice;
    nlohmann::json ratios = nlohmann::json::object(), rv = nlohmann::json::object();
    for (const auto& [k, v] : c.ratios) ratios[k] = finite_or_null(v);
    for (const auto& [k, v] : c.ratio_verdicts) rv[k] = verdict_json(v);
    j["ratios"] = ratios;
    j["ratio_verdicts"] = rv;
    nlohmann::json cmp = nlohmann::json::object(), cv = nlohmann::json::object();
    for (const auto& [k, v] : c.comparison) cmp[k] = finite_or_null(v);
    for (const auto& [k, v] : c.comparison_verdicts) cv[k] = verdict_json(v);
    j["comparison"] = cmp;
    j["comparison_verdicts"] = cv;
    nlohmann::json ext = nlohmann::json::array();
    for (const auto* list : {&c.extremes, &c.extremes_eq10})
      for (const PairedExtreme& e : *list) {
        const auto at = [](const Location& l) {
          return nlohmann::json{{"particle", l.particle}, {"x", l.x}, {"y", l.y}};
        };
        ext.push_back({{"metric", e.metric},
                       {"dem", finite_or_null(e.dem)},
                       {"dem_at", at(e.dem_at)},
                       {"fem_at_dem", finite_or_null(e.fem_at_dem)},
                       {"fem", finite_or_null(e.fem)},
                       {"fem_at", at(e.fem_at)},
                       {"dem_at_fem", finite_or_null(e.dem_at_fem)},
                       {"same_place", e.same_place}});
      }
    j["extremes"] = ext;
  }
  nlohmann::json gates = nlohmann::json::array();
  for (const auto& g : c.gates) {
    nlohmann::json e = {{"metric", g.gate.metric},
                        {"on", g.gate.on},
                        {"min", finite_or_null(g.gate.min)},
                        {"max", finite_or_null(g.gate.max)},
                        {"why", g.gate.why},
                        {"kind", g.gate.kind == GateKind::derived ? "derived" : "regression"}};
    if (!g.gate.measured_at.empty()) e["measured_at"] = g.gate.measured_at;
    e["value"] = g.skipped ? nlohmann::json(nullptr) : finite_or_null(g.value);
    e["pass"] = g.skipped ? nlohmann::json(nullptr) : nlohmann::json(g.pass);
    if (!g.note.empty()) e["note"] = g.note;
    if (g.unjudged) e["judged"] = false;  // fails the run (exit 1)
    gates.push_back(e);
  }
  j["gates"] = gates;
  if (c.has_fem) j["uncertified"] = uncertified_json(c);
  j["warnings"] = c.warnings;
  j["deprecations"] = s.deprecations;
  if (c.ran_dem) {
    const dem::Particles& p = c.dem.model.particles;
    if (p.size() > 0) {
      const auto [x0, x1] = std::minmax_element(p.x.begin(), p.x.end());
      const auto [y0, y1] = std::minmax_element(p.y.begin(), p.y.end());
      double tiles = 0;
      for (double a : c.dem.model.tiles.area) tiles += a;
      j["dem"]["body"] = {{"centres_x", {*x0, *x1}},
                          {"centres_y", {*y0, *y1}},
                          {"tiles_area_m2", tiles},
                          {"scene", {c.scene.geometry.width, c.scene.geometry.height}}};
    }
  }
  j["wall_s"] = c.wall_s;
  // The manifest: every file this case wrote, by name (they sit in the output folder).
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : c.files) files.push_back(fs::path(f).filename().string());
  j["files"] = files;
  return j;
}

}  // namespace bbm::compare

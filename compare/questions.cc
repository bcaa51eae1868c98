// Where the questions are asked and what they are: the compared metrics of a scene, the
// probes and cuts fixed by the DEM packing, and the FEM's answers at them on one level.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "compare/phases.h"

namespace bbm::compare {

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

std::string unit_of(const std::string& k) { return k.substr(k.rfind('_')); }

namespace {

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

}  // namespace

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

std::map<std::string, int> fibre_particles(const Probes& pr) {
  return {{"sx_mid_bottom_mpa", pr.mid_bottom}, {"sx_mid_top_mpa", pr.mid_top}};
}

// The fibre bands at the same particles (compare/fields.h, fibre_band).
std::map<std::string, int> fibre_band_particles(const Probes& pr) {
  return {{"sx_mid_bottom_band_mpa", pr.mid_bottom}, {"sx_mid_top_band_mpa", pr.mid_top}};
}

Places places(const Scene& s, const dem::DemRun& run, bool ran_dem) {
  Places at;
  at.probes = probes(s, run.model.particles);
  // Stresses: the consistent stress coarse-grained over windows of the packing's cell, and
  // eq. (10) as printed per particle (the *_eq10_* names).
  at.dem_answered = ran_dem && !run.result.stress.xx.empty();
  at.fibres = fibre_particles(at.probes);
  // The windows depend on the packing only (a run with --only fem asks the FEM on them too).
  at.windows = windowed_dem(s, run.model, at.dem_answered ? &run.result : nullptr,
                            fibre_band_particles(at.probes));
  return at;
}

// One FEM level's answers to the compared questions, asked at the particles, windows and cuts
// of the DEM model `m`: displacements at the particles' centres, the stresses averaged over
// the same windows (and, for eq. (10), the same discs), resultants across the same cuts. Each
// answer says what kind of quantity it is, so the convergence analysis judges it by its own
// rules (fem_reference/convergence.cc): window and disc averages are integrable (never
// singular), the field_* extremes over the body are not.
fem::LevelAnswers ask_fem(const Scene& s, const dem::Model& m, const Places& at,
                          const fem::Sampler& smp, FemFields& fields) {
  const dem::Particles& p = m.particles;
  const Probes& pr = at.probes;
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
  windowed_fem_metrics(at.windows, m, smp, at.fibres, q, fields);
  for (const auto& [k, v] : q)
    if (k.rfind("field_", 0) != 0 && fem::default_metric_kind(k) != fem::MetricKind::displacement &&
        fem::default_metric_kind(k) != fem::MetricKind::resultant)
      ans.kind[k] = fem::MetricKind::stress_average;
  return ans;
}

fem::MetricFn fem_questions(const Scene& s, const dem::Model& m) {
  // The windows depend on the packing only; the questions that compare with a DEM answer
  // (cmp_*, fem_at_dem_*) are not asked without one.
  auto at = std::make_shared<Places>();
  at->probes = probes(s, m.particles);
  at->fibres = fibre_particles(at->probes);
  at->windows = windowed_dem(s, m, nullptr, fibre_band_particles(at->probes));
  return [s, &m, at](const fem::Sampler& smp) {
    FemFields fields;
    return ask_fem(s, m, *at, smp, fields);
  };
}

}  // namespace bbm::compare

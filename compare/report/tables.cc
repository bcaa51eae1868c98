// The report tables of a comparison: CSV rows, the paper's Table 3 layout (Markdown and
// terminal), the gates table and a reading in words.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "cases/analytic.h"
#include "compare/compare.h"
#include "compare/report/case_report.h"
#include "compare/fields.h"
#include "compare/report/report.h"

namespace bbm::compare {

namespace {

std::string fx(double v, int prec) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

}  // namespace

std::string csv_header() {
  return "case,lambda,metric,dem,fem,fem_error,singular,ratio,analytic,fem_status\n";
}

std::string csv_rows(const CaseComparison& c) {
  std::ostringstream o;
  o.precision(10);
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(10);
    if (std::isfinite(v)) s << v;
    return s.str();
  };
  for (const std::string& k : c.asked) {
    const bool f = c.has_fem && c.fem.metrics.count(k);
    if (!c.dem_metrics.count(k) && !f) continue;
    const fem::ConvergedMetric* fm = f ? &c.fem.metrics.at(k) : nullptr;
    const auto a = c.analytic.find(k);
    o << c.scene.name << "," << c.lambda << "," << k << ","
      << (c.dem_metrics.count(k) ? num(c.dem_metrics.at(k)) : "") << ","
      << (fm ? num(fm->value) : "") << ","
      << (fm && fm->verdict.gateable() ? num(fm->verdict.error_estimate) : "") << ","
      << (fm ? (fm->verdict.status == Status::singular ? "true" : "false") : "") << ","
      << (c.ratios.count(k) ? num(c.ratios.at(k)) : "") << ","
      << (a != c.analytic.end() ? num(a->second) : "") << ","
      << (fm ? status_name(fm->verdict.status) : "") << "\n";
  }
  return o.str();
}

namespace {

struct Row {
  const char* metric;
  const char* label;
  const char* unit;
};
const Row kTable3[] = {{"uy_max_mm", "u_y,max", "mm"},
                       {"sx_max_mpa", "sigma_x,max", "MPa"},
                       {"sx_min_mpa", "sigma_x,min", "MPa"},
                       {"txy_abs_mpa", "tau_xy,abs", "MPa"},
                       {"sy_max_mpa", "sigma_y,max", "MPa"},
                       {"sy_min_mpa", "sigma_y,min", "MPa"}};
const Row kWellPosed[] = {{"uy_mid_mm", "u_y at midspan", "mm"},
                          {"uy_top_mean_mm", "mean u_y of the top edge", "mm"},
                          {"uy_tip_mm", "u_y at mid-height of the right edge", "mm"},
                          {"sx_mid_bottom_mpa", "sigma_x, midspan bottom window", "MPa"},
                          {"sx_mid_top_mpa", "sigma_x, midspan top window", "MPa"},
                          {"sx_mid_bottom_band_mpa", "sigma_x, midspan bottom 1.5-pitch band", "MPa"},
                          {"sx_mid_top_band_mpa", "sigma_x, midspan top 1.5-pitch band", "MPa"},
                          {"v_quarter_kn", "|V| at L/4", "kN"},
                          {"m_mid_knm", "|M| at midspan", "kN m"},
                          {"m_end_knm", "|M| at the end", "kN m"}};

std::string sci(double v) {
  std::ostringstream e;
  e << std::scientific << std::setprecision(0) << v;
  return e.str();
}

// The status beside a number: "exact", "± 2e-05", "not_converged", "singular, h^-0.23 vs
// h^-0.22" (observed against the corner's Williams exponent, when they are known), ...
std::string status_of(const Verdict& v, double scale = 1.0) {
  if (v.status == Status::converged && std::isfinite(v.error_estimate))
    return "± " + sci(v.error_estimate * scale);
  if (v.status == Status::singular && std::isfinite(v.observed_exponent) &&
      std::isfinite(v.expected_exponent))
    return "singular, h^" + fx(v.observed_exponent, 2) + " vs h^" + fx(v.expected_exponent, 2);
  return status_name(v.status);
}

// The FEM verdict of every compared metric, with its kind and reason, under the table.
std::string fem_verdicts_md(const CaseComparison& c) {
  if (!c.has_fem) return "";
  const fem::Study& st = c.fem;
  std::ostringstream o;
  o << "FEM verdicts (Q" << c.scene.fem.degree << ", " << st.levels.size() << " levels to "
    << st.finest.dofs << " DOFs, " << st.finest.solver << "; stopped: " << st.stop_reason;
  if (!st.failure.empty()) o << ", " << st.failure;
  o << "):\n\n";
  for (const std::string& k : c.asked) {
    if (!st.metrics.count(k)) continue;
    const auto& m = st.metrics.at(k);
    o << "- `" << k << "` " << status_name(m.verdict.status);
    if (m.verdict.gateable()) o << " ± " << sci(m.verdict.error_estimate);
    o << " (" << fem::kind_name(m.kind) << "): " << m.verdict.reason << "\n";
  }
  for (const auto& [k, m] : st.metrics)
    if (k.rfind("field_", 0) == 0 && m.verdict.status == Status::singular)
      o << "- `" << k << "` singular: " << m.verdict.reason << "\n";
  return o.str();
}

const Verdict* find(const std::map<std::string, Verdict>& m, const std::string& k) {
  const auto it = m.find(k);
  return it == m.end() ? nullptr : &it->second;
}

std::string value_cell(const std::map<std::string, double>& values,
                       const std::map<std::string, Verdict>& verdicts, const std::string& k,
                       int prec) {
  if (!values.count(k)) return "-";
  const Verdict* v = find(verdicts, k);
  return fx(values.at(k), prec) + (v ? " (" + status_of(*v) + ")" : "");
}

std::string fem_cell(const CaseComparison& c, const std::string& k, int prec) {
  if (!c.has_fem || !c.fem.metrics.count(k)) return "-";
  const Verdict* v = find(c.fem_verdicts, k);
  return fx(c.fem.metrics.at(k).value, prec) + (v ? " (" + status_of(*v) + ")" : "");
}

std::string ratio_cell(const CaseComparison& c, const std::string& k) {
  if (!c.ratios.count(k)) return "-";
  const Verdict* v = find(c.ratio_verdicts, k);
  return fx(100 * c.ratios.at(k), 1) + " %" + (v ? " (" + status_of(*v, 100.0) + ")" : "");
}

// Asked of this scene and answered by at least one method (a run with --only fem has no DEM).
bool asked(const CaseComparison& c, const std::string& k) {
  const bool any = c.dem_metrics.count(k) || (c.has_fem && c.fem.metrics.count(k));
  return any && std::find(c.asked.begin(), c.asked.end(), k) != c.asked.end();
}

bool is_extreme(const std::string& k) {
  for (const ExtremeSpec& e : extreme_specs())
    if (k == e.metric) return true;
  return false;
}

std::string where(const Location& l) {
  if (!l.known()) return "-";
  std::ostringstream o;
  o << "particle " << l.particle << " (" << fx(l.x, 3) << ", " << fx(l.y, 3) << ")";
  return o.str();
}

}  // namespace

std::string table3_md(const CaseComparison& c) {
  const Scene& s = c.scene;
  std::ostringstream o;
  const bool paper = s.paper && !s.paper->fem.empty();
  o << "Stresses: the consistent particle stress (every force on the particle over its tile) "
       "summed over a window of 2 x 2 primitive cells around each large disc, against the FEM "
       "averaged over the same window; beside it eq. (10) as printed (bond forces only, over "
       "pi r^2 b) against the FEM averaged over the same disc (dem/README.md). Every number "
       "carries its status.\n\n";
  o << "| quantity | unit | FEM ours | DEM ours | DEM/FEM ours | DEM eq. (10) | FEM disc average | "
       "DEM/FEM eq. (10) |"
    << (paper ? " FEM paper | DEM paper | DEM/FEM paper |" : "")
    << " FEM field extreme | closed form |\n|---|---|---|---|---|---|---|---|"
    << (paper ? "---|---|---|" : "") << "---|---|\n";
  auto row = [&](const Row& r, bool with_paper) {
    const std::string k = r.metric;
    if (!asked(c, k)) return;
    const std::string e = eq10_name(k);
    const bool ext = is_extreme(k);
    o << "| " << r.label << " | " << r.unit << " | " << fem_cell(c, k, 4) << " | "
      << value_cell(c.dem_metrics, c.dem_verdicts, k, 4) << " | " << ratio_cell(c, k) << " | "
      << (ext ? value_cell(c.dem_metrics, c.dem_verdicts, e, 4) : "-") << " | "
      << (ext ? fem_cell(c, e, 4) : "-") << " | " << (ext ? ratio_cell(c, e) : "-") << " |";
    if (paper) {
      if (with_paper && s.paper->fem.count(k) && s.paper->dem.count(k))
        o << " " << fx(s.paper->fem.at(k), 3) << " | " << fx(s.paper->dem.at(k), 3) << " | "
          << fx(100 * s.paper->dem.at(k) / s.paper->fem.at(k), 1) << " % |";
      else
        o << " - | - | - |";
    }
    o << " " << fem_cell(c, "field_" + k, 4) << " | "
      << (c.analytic.count(k) ? fx(c.analytic.at(k), 4) : "-") << " |\n";
  };
  for (const Row& r : kTable3) row(r, true);
  for (const Row& r : kWellPosed) row(r, false);
  if (const std::string a = analytic_assumptions(s); !a.empty())
    o << "\nClosed forms: " << a << ".\n";
  o << "\n" << fem_verdicts_md(c);
  if (c.comparison.count("field_l2_rel")) {
    const Verdict* v = find(c.comparison_verdicts, "field_l2_rel");
    o << "\nStress field against the FEM, "
      << static_cast<int>(c.comparison.count("windows_compared")
                              ? c.comparison.at("windows_compared") : 0)
      << " windows away from singular corners: relative L2 error "
      << fx(100 * c.comparison.at("field_l2_rel"), 1) << " %"
      << (v ? " (" + status_of(*v, 100.0) + " %)" : "") << ", largest window error "
      << fx(100 * c.comparison.at("field_max_rel"), 1) << " % of the largest stress";
    if (c.comparison.count("field_l2_rel_eq10"))
      o << "; eq. (10) per particle against disc averages: "
        << fx(100 * c.comparison.at("field_l2_rel_eq10"), 1) << " % (largest "
        << fx(100 * c.comparison.at("field_max_rel_eq10"), 1) << " %)";
    o << ".\n";
  }
  return o.str();
}

std::string extremes_md(const CaseComparison& c) {
  if (c.extremes.empty()) return "";
  std::ostringstream o;
  o << "Extremes where they are: each method's extreme with its place, each method at the "
       "other's place (\"twin\": different places holding equal values in both methods, as "
       "mirror images).\n\n"
       "| extreme | stress | DEM | at | FEM there | FEM | at | DEM there | same place |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto* list : {&c.extremes, &c.extremes_eq10})
    for (const PairedExtreme& e : *list) {
      if (!asked(c, list == &c.extremes ? e.metric : e.metric.substr(0, e.metric.find("_eq10")) +
                                                         "_mpa"))
        continue;
      o << "| " << e.metric << " | "
        << (list == &c.extremes ? "consistent, windows" : "eq. (10), discs") << " | "
        << fx(e.dem, 4) << " | " << where(e.dem_at) << " | " << fx(e.fem_at_dem, 4) << " | "
        << fx(e.fem, 4) << " | " << where(e.fem_at) << " | " << fx(e.dem_at_fem, 4) << " | "
        << e.same_place << " |\n";
    }
  return o.str();
}

std::string body_md(const CaseComparison& c) {
  const dem::Particles& p = c.dem.model.particles;
  if (p.size() == 0) return "";
  const auto [x0, x1] = std::minmax_element(p.x.begin(), p.x.end());
  const auto [y0, y1] = std::minmax_element(p.y.begin(), p.y.end());
  double tiles = 0;
  for (double a : c.dem.model.tiles.area) tiles += a;
  const Geometry& g = c.scene.geometry;
  std::ostringstream o;
  o << "DEM body: particle centres span [" << fx(*x0, 4) << ", " << fx(*x1, 4) << "] x ["
    << fx(*y0, 4) << ", " << fx(*y1, 4) << "] m, their tiles cover " << fx(tiles, 4)
    << " m^2; scene body [0, " << fx(g.width, 4) << "] x [0, " << fx(g.height, 4) << "] m, "
    << fx(g.width * g.height, 4) << " m^2.\n";
  if (!c.scene.dem.calibration_note.empty())
    o << "\nCalibration (chosen before the solve) " << c.scene.dem.calibration_note << ".\n";
  for (const std::string& w : c.warnings) o << "\n**Warning**: " << w << "\n";
  return o.str();
}

std::string table3_text(const CaseComparison& c) {
  std::ostringstream o;
  o << "  " << std::left << std::setw(18) << "metric" << std::right << std::setw(12) << "FEM"
    << std::setw(12) << "DEM" << std::setw(9) << "DEM/FEM" << "  " << std::left
    << std::setw(15) << "status" << std::right << std::setw(9) << "eq.(10)" << "   FEM note\n";
  auto row = [&](const Row& r) {
    const std::string k = r.metric;
    if (!asked(c, k)) return;
    const Verdict* v = find(c.ratio_verdicts, k);
    if (!v) v = find(c.dem_verdicts, k);
    o << "  " << std::left << std::setw(18) << k << std::right << std::setw(12)
      << (c.has_fem && c.fem.metrics.count(k) ? fx(c.fem.metrics.at(k).value, 4) : "-")
      << std::setw(12) << (c.dem_metrics.count(k) ? fx(c.dem_metrics.at(k), 4) : "-")
      << std::setw(9) << (c.ratios.count(k) ? fx(100 * c.ratios.at(k), 1) + "%" : "-") << "  "
      << std::left
      << std::setw(15) << (v ? std::string(status_name(v->status)) : "-") << std::right
      << std::setw(9)
      << (c.ratios.count(eq10_name(k)) ? fx(100 * c.ratios.at(eq10_name(k)), 1) + "%" : "");
    const std::string f = "field_" + k;
    if (c.has_fem && c.fem.metrics.count(f) && c.fem.metrics.at(f).verdict.status == Status::singular)
      o << "   FEM field extreme " << fx(c.fem.metrics.at(f).value, 3) << " singular";
    o << "\n";
  };
  for (const Row& r : kTable3) row(r);
  for (const Row& r : kWellPosed) row(r);
  for (const PairedExtreme& e : c.extremes)
    if (asked(c, e.metric))
      o << "  " << e.metric << ": DEM " << fx(e.dem, 3) << " at " << where(e.dem_at)
        << " (FEM there " << fx(e.fem_at_dem, 3) << "); FEM " << fx(e.fem, 3) << " at "
        << where(e.fem_at) << " (DEM there " << fx(e.dem_at_fem, 3) << "); same place: "
        << e.same_place << "\n";
  if (c.comparison.count("field_l2_rel"))
    o << "  stress field (windows): L2 error " << fx(100 * c.comparison.at("field_l2_rel"), 1)
      << "%, max " << fx(100 * c.comparison.at("field_max_rel"), 1) << "%"
      << (c.comparison.count("field_l2_rel_eq10")
              ? "; eq. (10) per particle: L2 " + fx(100 * c.comparison.at("field_l2_rel_eq10"), 1) + "%"
              : "")
      << "\n";
  return o.str();
}

std::string gates_md(const std::vector<const CaseComparison*>& cases) {
  std::ostringstream o;
  auto bound = [](double v) {  // enough digits to tell a derived 1 +- 1e-9 from 1
    std::ostringstream b;
    b << std::setprecision(10) << v;
    return std::isfinite(v) ? b.str() : std::string("-");
  };
  for (const GateKind kind : {GateKind::derived, GateKind::regression}) {
    const bool derived = kind == GateKind::derived;
    o << (derived ? "### Derived gates (accuracy claims: exact statics, closed forms with their "
                    "model error, the paper's numbers, proven bounds)\n\n"
                  : "\n### Regression bands (not accuracy claims: they catch a change from the "
                    "value measured at the commit named)\n\n")
      << "| case | metric | on | value | min | max | result | "
      << (derived ? "derivation" : "measured at | note") << " |\n|---|---|---|---|---|---|---|"
      << (derived ? "---|" : "---|---|") << "\n";
    for (const auto* c : cases)
      for (const auto& g : c->gates) {
        if (g.gate.kind != kind) continue;
        o << "| " << c->scene.name << " | " << g.gate.metric << " | " << g.gate.on << " | "
          << (g.skipped ? "-" : fx(g.value, 4)) << " | " << bound(g.gate.min) << " | "
          << bound(g.gate.max) << " | "
          << (g.unjudged ? "**cannot be judged** (fails the run): " + g.note
                      : g.skipped ? "skipped: " + g.note : (g.pass ? "pass" : "**FAIL**")) << " | "
          << (derived ? g.gate.why : g.gate.measured_at + " | " + g.gate.why) << " |\n";
      }
  }
  return o.str();
}

std::string reading_md(const CaseComparison& c) {
  std::ostringstream o;
  if (!c.has_fem) return "";
  auto pct = [&](const char* k) {
    return c.ratios.count(k) ? fx(100 * c.ratios.at(k), 1) + " %" : std::string();
  };
  o << "Reading: ";
  const std::string d = pct("uy_max_mm");
  if (!d.empty()) {
    const double r = c.ratios.at("uy_max_mm");
    o << "the DEM's largest deflection is " << d << " of the FEM's: the DEM is "
      << (r < 1 ? "stiffer" : "softer") << " (stiffness ratio DEM/FEM " << fx(1 / r, 2)
      << "). ";
  }
  int singular = 0;
  for (const auto& [k, m] : c.fem.metrics)
    if (m.verdict.status == Status::singular && k.rfind("field_", 0) == 0) ++singular;
  if (singular)
    o << singular << " FEM field extreme(s) grow under refinement (singular corners) and are "
                     "compared through window averages instead. ";
  for (const char* k : {"v_quarter_kn", "m_mid_knm"})
    if (c.ratios.count(k)) o << k << " (section resultant) " << pct(k) << ". ";
  if (c.comparison.count("field_l2_rel"))
    o << "The coarse-grained consistent stress differs from the FEM window averages by "
      << fx(100 * c.comparison.at("field_l2_rel"), 1) << " % (relative L2)"
      << (c.comparison.count("field_l2_rel_eq10")
              ? "; eq. (10) per particle from the disc averages by " +
                    fx(100 * c.comparison.at("field_l2_rel_eq10"), 1) + " %"
              : "")
      << ".";
  o << "\n";
  return o.str();
}

}  // namespace bbm::compare

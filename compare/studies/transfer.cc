#include "compare/studies/transfer.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "compare/compare.h"
#include "dem/policy.h"

namespace bbm::compare {

namespace {

std::string fx(double v, int p) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(p) << v;
  return o.str();
}


// The midspan fibre stresses: the one-cell edge windows and the 1.5-pitch bands
// (compare/fields.h, fibre_band). The goal's 5 % is judged on the bands: the one-cell window
// reads 1 - delta/2 of the stress under the section policy by construction (README,
// "Calibration that transfers"), a quadrature of that policy, not a stress error.
bool is_fibre(const std::string& m) {
  return m == "sx_mid_top_mpa" || m == "sx_mid_bottom_mpa" || m == "sx_mid_top_band_mpa" ||
         m == "sx_mid_bottom_band_mpa";
}


// A ratio as the tables print it: with a mark when its verdict (the weaker of the DEM's and
// the FEM's, cases/verdict.h) is not exact or converged: "?" undetermined, "+" not converged
// to fem.tolerance (its bound, in the CSV, may still be small), "s" singular.
std::string cell(const TransferRow& r, int p) {
  const char* mark = r.verdict.gateable()                          ? ""
                     : r.verdict.status == Status::not_converged ? "+"
                     : r.verdict.status == Status::singular      ? "s"
                                                                 : "?";
  return fx(r.ratio, p) + mark;
}

// "within": yes when every ratio at 10 rows or more has a gateable verdict and lies within
// `tol` of 1 with its error bar; "no" when a gateable one lies outside by more than its bar;
// otherwise "undetermined", with the count of ratios that have no converged reference.
std::string within(const std::vector<const TransferRow*>& rs, double tol) {
  if (rs.empty()) return "-";
  int open = 0;
  bool out = false, unsure = false;
  for (const TransferRow* r : rs) {
    if (!r->verdict.gateable()) {
      ++open;
      continue;
    }
    const double e = std::isfinite(r->verdict.error_estimate) ? r->verdict.error_estimate : 0.0;
    if (std::abs(r->ratio - 1) - e > tol) out = true;
    if (std::abs(r->ratio - 1) + e > tol) unsure = true;
  }
  if (out) return "**no**";
  if (open == 0 && !unsure) return "yes";
  return "undetermined (" + std::to_string(open) + " of " + std::to_string(rs.size()) +
         " without a converged FEM)";
}

}  // namespace

std::string deflection_metric(const Scene& s) {
  if (s.analytic == AnalyticKind::axial) return "uy_top_mean_mm";
  if (s.analytic == AnalyticKind::cantilever_end_load) return "uy_tip_mm";
  return "uy_mid_mm";
}

namespace {

// The scene of one cell of the table: the packing, the spacing and the policy set, the shipped
// gates dropped (their bands are for the shipped size and policy), the fibre bands asked of
// every beam, the reference's degree and tolerance, the calibration resolved.
Scene cell_scene(const std::string& file, const TransferOptions& o, Packing pk, double spacing,
                 CalibrationPolicy pol, bool column) {
  std::ostringstream sp;
  sp.precision(17);
  sp << spacing;
  std::vector<Override> sets{{"dem.packing", packing_name(pk)},
                             {"dem.spacing", sp.str()},
                             {"dem.calibration", std::string("\"") +
                                                     calibration_name(pol) + "\""}};
  if (pol == CalibrationPolicy::paper) {
    std::ostringstream l;
    l << dem::table2_lambda(pk);
    sets.push_back({"dem.lambda", l.str()});
  }
  Scene s = load_scene(file, sets);
  s.gates.clear();  // the shipped bands are for the shipped size and policy
  std::vector<std::string> judged{deflection_metric(s)};
  if (!column) {  // the fibre bands are asked of every beam, also one that lists its metrics
    std::vector<std::string> asked = scene_metrics(s);
    for (const char* b : {"sx_mid_top_band_mpa", "sx_mid_bottom_band_mpa"}) {
      if (std::find(asked.begin(), asked.end(), b) == asked.end()) asked.push_back(b);
      judged.push_back(b);
    }
    s.compare.metrics = asked;
  }
  if (o.fem_degree > 0) {
    s.fem.degree = o.fem_degree;
    s.fem.degree_auto = false;
    s.fem.converge_on = judged;
  }
  if (o.fem_tolerance > 0) s.fem.tolerance = o.fem_tolerance;
  s.fem.refinements = std::max(s.fem.refinements, o.fem_refinements);
  s.fem.refinements_given = true;
  dem::resolve_calibration(s, o.cache_dir);
  return s;
}

// The first policy's fibre ratios and verdicts at one packing and size.
using FreshFibres = std::map<std::string, std::pair<double, Verdict>>;

// The rows of one cell: the deflection and, for a beam, the midspan fibres and moment.
void add_cell_rows(const Scene& s, const CaseComparison& c, bool reused, Packing pk, int n,
                   double spacing, CalibrationPolicy pol, bool column, FreshFibres& fresh,
                   std::vector<TransferRow>& out) {
  std::vector<std::string> metrics{deflection_metric(s)};
  if (!column)
    for (const char* m : {"sx_mid_top_mpa", "sx_mid_bottom_mpa", "sx_mid_top_band_mpa",
                          "sx_mid_bottom_band_mpa", "m_mid_knm"})
      metrics.push_back(m);
  for (const std::string& m : metrics) {
    if (!c.ratios.count(m)) continue;
    TransferRow r;
    r.scene = s.name;
    r.metric = m;
    r.packing = pk;
    r.policy = pol;
    r.rows = n;
    r.spacing = spacing;
    r.lambda = s.dem.lambda();
    r.bond_young = s.dem.bond_young.value_or(s.material.young);
    r.dem = c.dem_metrics.at(m);
    r.fem = c.fem.metrics.at(m).value;
    r.ratio = c.ratios.at(m);
    r.verdict = c.ratio_verdicts.at(m);
    // A reused study re-asks the windowed (fibre) questions of its finest level only, without
    // an estimate; the windows are the first policy's (the packing and spacing are the same),
    // so that study's relative error estimate holds for them.
    if (is_fibre(m)) {
      if (!reused) {
        fresh[m] = {r.ratio, r.verdict};
      } else if (fresh.count(m)) {
        const auto& [r0, v0] = fresh.at(m);
        Verdict v = v0;
        if (std::isfinite(v0.error_estimate))
          v.error_estimate = v0.error_estimate / std::abs(r0) * std::abs(r.ratio);
        r.verdict = v;
      }
    }
    out.push_back(r);
  }
}

}  // namespace

std::vector<TransferRow> transfer_table(const TransferOptions& o, std::ostream* log) {
  std::vector<TransferRow> out;
  for (const std::string& file : o.scenes) {
    const Scene base = load_scene(file);
    const bool column = base.analytic == AnalyticKind::axial;
    const double depth = column ? base.geometry.width : base.geometry.height;
    for (Packing pk : o.packings)
      for (int n : o.rows) {
        const double spacing = depth / n;
        fem::Study study;
        bool have_study = false;
        FreshFibres fresh;  // first policy's fibres
        for (CalibrationPolicy pol : o.policies) {
          const Scene s = cell_scene(file, o, pk, spacing, pol, column);
          CompareOptions co;
          co.fem_study = have_study ? &study : nullptr;
          co.fem_cache_dir = o.fem_cache_dir;
          const CaseComparison c = compare_case(s, s.dem.lambda(), co);
          if (!have_study) {
            study = c.fem;
            have_study = true;
          }
          add_cell_rows(s, c, co.fem_study != nullptr, pk, n, spacing, pol, column, fresh, out);
          if (log && o.progress)
            *log << "  " << s.name << " " << packing_name(pk) << " " << n << " rows "
                 << calibration_name(pol) << ": " << deflection_metric(s) << " DEM/FEM "
                 << (c.ratios.count(deflection_metric(s))
                         ? fx(c.ratios.at(deflection_metric(s)), 4)
                         : std::string("-"))
                 << "\n";
        }
      }
  }
  return out;
}

std::string transfer_csv(const std::vector<TransferRow>& rows) {
  std::ostringstream o;
  o.precision(10);
  o << "scene,packing,rows,spacing,policy,lambda,bond_young,metric,dem,fem,ratio,status,"
       "error_estimate\n";
  for (const TransferRow& r : rows)
    o << r.scene << "," << packing_name(r.packing) << "," << r.rows << "," << r.spacing << ","
      << calibration_name(r.policy) << "," << r.lambda << "," << r.bond_young << "," << r.metric
      << "," << r.dem << "," << r.fem << "," << r.ratio << "," << status_name(r.verdict.status)
      << "," << r.verdict.error_estimate << "\n";
  return o.str();
}

namespace {

// The rows by scene, packing and policy, and by rows across the depth within each.
using Key = std::tuple<std::string, Packing, CalibrationPolicy>;
using BySize = std::map<int, const TransferRow*>;
struct Index {
  std::vector<std::string> scenes;
  std::set<int> sizes;
  std::map<Key, BySize> defl, top, bot, top1, bot1;
  std::set<CalibrationPolicy> pols;
  std::set<Packing> packs;
};

Index index_rows(const std::vector<TransferRow>& rows) {
  Index x;
  for (const TransferRow& r : rows) {
    if (std::find(x.scenes.begin(), x.scenes.end(), r.scene) == x.scenes.end())
      x.scenes.push_back(r.scene);
    x.sizes.insert(r.rows);
  }
  for (const TransferRow& r : rows) {
    const Key k{r.scene, r.packing, r.policy};
    if (r.metric.rfind("uy_", 0) == 0) x.defl[k][r.rows] = &r;
    if (r.metric == "sx_mid_top_band_mpa") x.top[k][r.rows] = &r;
    if (r.metric == "sx_mid_bottom_band_mpa") x.bot[k][r.rows] = &r;
    if (r.metric == "sx_mid_top_mpa") x.top1[k][r.rows] = &r;
    if (r.metric == "sx_mid_bottom_mpa") x.bot1[k][r.rows] = &r;
  }
  for (const TransferRow& r : rows) x.pols.insert(r.policy);
  for (const TransferRow& r : rows) x.packs.insert(r.packing);
  return x;
}

// Monotone: the ratio moves one way as the discs shrink. A step has a direction only when it
// exceeds the two ratios' error bars together (the reference's bound and the DEM's round-off),
// and both are gateable. A series with a resolved turn is not monotone; one without, but with a
// step of unknown direction, is unresolved (it may or may not turn there); monotone means every
// step resolved and all one way.
enum class Trend { monotone, turns, unresolved };
Trend trend_of(const BySize& byn) {
  int dir = 0;
  bool mono = true, resolved = true;
  const TransferRow* prev = nullptr;
  for (const auto& [n, r] : byn) {
    if (prev) {
      const bool known = prev->verdict.gateable() && r->verdict.gateable();
      const double bars = known ? prev->verdict.error_estimate + r->verdict.error_estimate : 0;
      if (!known || !std::isfinite(bars) || std::abs(r->ratio - prev->ratio) <= bars) {
        resolved = false;  // no direction known for this step
      } else {
        const int d = r->ratio > prev->ratio ? 1 : -1;
        if (dir != 0 && d != dir) mono = false;
        dir = d;
      }
    }
    prev = r;
  }
  if (!resolved && mono) return Trend::unresolved;
  return mono ? Trend::monotone : Trend::turns;
}

// "ratio (scene, packing, rows, top|bottom)" of the worst row, or "-".
std::string where(const TransferRow* r) {
  return r ? cell(*r, 4) + " (" + r->scene + ", " + packing_name(r->packing) + ", " +
                 std::to_string(r->rows) +
                 (r->metric.find("_top_") != std::string::npos      ? ", top"
                  : r->metric.find("_bottom_") != std::string::npos ? ", bottom"
                                                                    : "") +
                 ")"
           : std::string("-");
}

// Worse: further from 1.
bool worse(const TransferRow* r, const TransferRow* than) {
  return !than || std::abs(r->ratio - 1) > std::abs(than->ratio - 1);
}

// One policy's summary line: the worst deflection and fibre band at 10 rows or more, whether
// all are within the goals, and how many series are monotone.
void summary_line(const Index& x, CalibrationPolicy pol, std::ostringstream& o) {
  const TransferRow* worst = nullptr;
  const TransferRow* worst_f = nullptr;
  const TransferRow* worst_1 = nullptr;
  std::vector<const TransferRow*> judged_d, judged_f;
  int series = 0, monotone = 0, unresolved = 0;
  for (const auto& [k, byn] : x.defl) {
    if (std::get<2>(k) != pol) continue;
    ++series;
    for (const auto& [n, r] : byn) {
      if (n >= 10) judged_d.push_back(r);
      if (n >= 10 && worse(r, worst)) worst = r;
    }
    const Trend tr = trend_of(byn);
    if (tr == Trend::unresolved) ++unresolved;
    monotone += tr == Trend::monotone;
  }
  for (auto* m : {&x.top, &x.bot, &x.top1, &x.bot1})
    for (const auto& [k, byn] : *m) {
      if (std::get<2>(k) != pol) continue;
      const bool band = m == &x.top || m == &x.bot;
      const TransferRow*& w = band ? worst_f : worst_1;
      for (const auto& [n, r] : byn) {
        if (n >= 10 && band) judged_f.push_back(r);
        if (n >= 10 && worse(r, w)) w = r;
      }
    }
  o << "| " << calibration_name(pol) << " | " << where(worst) << " | " << within(judged_d, 0.02)
    << " | " << monotone << " of " << series
    << (unresolved ? " (" + std::to_string(unresolved) + " unresolved)" : std::string())
    << " | " << where(worst_f) << " | "
    << within(judged_f, 0.05) << " | " << where(worst_1) << " |\n";
}

// The fibre bands by packing: the square lattices are cubic continua (nu 0 and 0.18, E at
// 45 degrees not E), the hexagonal one is isotropic (dem/README.md, "Calibration policies").
void bands_by_packing(const Index& x, std::ostringstream& o) {
  o << "\nMidspan fibre bands by packing, rows >= 10: worst DEM/FEM (where), within 5 %\n\n| policy |";
  for (Packing pk : x.packs) o << " " << packing_name(pk) << " |";
  o << "\n|---|";
  for (size_t k = 0; k < x.packs.size(); ++k) o << "---|";
  o << "\n";
  for (CalibrationPolicy pol : x.pols) {
    o << "| " << calibration_name(pol) << " |";
    for (Packing pk : x.packs) {
      const TransferRow* w = nullptr;
      std::vector<const TransferRow*> judged;
      for (auto* m : {&x.top, &x.bot})
        for (const auto& [k, byn] : *m) {
          if (std::get<2>(k) != pol || std::get<1>(k) != pk) continue;
          for (const auto& [n, r] : byn)
            if (n >= 10) {
              judged.push_back(r);
              if (worse(r, w)) w = r;
            }
        }
      o << " " << (w ? cell(*w, 4) + " (" + w->scene + ", " + std::to_string(w->rows) +
                           (w->metric.find("_top_") != std::string::npos ? ", top)" : ", bottom)")
                     : std::string("-"))
        << ", " << within(judged, 0.05) << " |";
    }
    o << "\n";
  }
}

// One scene's table: DEM/FEM of the deflection by size, the fibre bands beside it.
void scene_table(const Index& x, const std::string& sc, std::ostringstream& o) {
  o << "#### " << sc << ": DEM/FEM of the deflection (midspan fibre bands top / bottom)\n\n"
    << "| packing | policy | lambda | E_bond/E |";
  for (int n : x.sizes) o << " " << n << " rows |";
  o << "\n|---|---|---|---|";
  for (size_t k = 0; k < x.sizes.size(); ++k) o << "---|";
  o << "\n";
  for (const auto& [k, byn] : x.defl) {
    if (std::get<0>(k) != sc) continue;
    const TransferRow* any = byn.begin()->second;
    const auto it10 = byn.lower_bound(10);
    const TransferRow* ref = it10 != byn.end() ? it10->second : any;
    o << "| " << packing_name(std::get<1>(k)) << " | " << calibration_name(std::get<2>(k))
      << " | " << fx(ref->lambda, 4) << (byn.size() > 1 && std::get<2>(k) == CalibrationPolicy::column
                                             ? " (at " + std::to_string(ref->rows) + ")"
                                             : "")
      << " | " << fx(ref->bond_young / 30e9, 4) << " |";
    for (int n : x.sizes) {
      const auto f = byn.find(n);
      o << " " << (f == byn.end() ? std::string("-") : cell(*f->second, 4));
      if (x.top.count(k) && x.bot.count(k) && x.top.at(k).count(n) && x.bot.at(k).count(n))
        o << " (" << cell(*x.top.at(k).at(n), 3) << " / " << cell(*x.bot.at(k).at(n), 3) << ")";
      o << " |";
    }
    o << "\n";
  }
  o << "\n";
}

}  // namespace

std::string transfer_md(const std::vector<TransferRow>& rows) {
  std::ostringstream o;
  const Index x = index_rows(rows);
  // Summary per policy.
  o << "| policy | worst deflection DEM/FEM, rows >= 10 (where) | within 2 % | monotone series "
       "| worst midspan fibre band DEM/FEM, rows >= 10 (where) | within 5 % | worst one-cell "
       "fibre window (not judged) |\n|---|---|---|---|---|---|---|\n";
  for (CalibrationPolicy pol : x.pols) summary_line(x, pol, o);
  bands_by_packing(x, o);
  o << "\nMarks: `?` undetermined, `+` not converged to fem.tolerance, `s` singular (the weaker "
       "of the DEM's and the FEM's verdicts; the CSV has each status and error bar). \"within\" "
       "is yes only when every ratio at 10 rows or more has a converged reference and is within "
       "the goal with its error bar; no when a converged one is outside it beyond its bar. A "
       "series is monotone when every step between sizes exceeds the two ratios' error bars "
       "and all go one way; unresolved when no resolved step turns but some step is within "
       "its bars.\n\n";
  for (const std::string& sc : x.scenes) scene_table(x, sc, o);
  return o.str();
}

std::string transfer_svg(const std::vector<TransferRow>& rows) {
  return transfer_svg(rows, "deflection");
}

std::string transfer_svg(const std::vector<TransferRow>& rows, const std::string& what) {
  const bool band = what != "deflection";
  auto charted = [&](const TransferRow& r) {
    return band ? r.metric == "sx_mid_" + what + "_band_mpa" : r.metric.rfind("uy_", 0) == 0;
  };
  const std::string title = band ? what + " fibre band DEM/FEM" : "deflection DEM/FEM";
  std::vector<std::string> scenes;
  for (const TransferRow& r : rows)
    if (charted(r) && std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end())
      scenes.push_back(r.scene);
  const int pw = 360, ph = 260, m = 45, cols = 3;
  const int nrow = (static_cast<int>(scenes.size()) + cols - 1) / cols;
  const double ylo = 0.6, yhi = band ? 1.4 : 1.1, xlo = std::log(4.0), xhi = std::log(50.0);
  const double goal = band ? 0.05 : 0.02;  // the goal, drawn dotted
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << cols * pw + 200 << "\" height=\""
    << nrow * ph + 30 << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const char* colours[4] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
  const char* dashes[3] = {"", "6,3", "2,2"};
  for (size_t p = 0; p < scenes.size(); ++p) {
    const int ox = static_cast<int>(p % cols) * pw, oy = static_cast<int>(p / cols) * ph + 20;
    auto X = [&](double n) { return ox + m + (std::log(n) - xlo) / (xhi - xlo) * (pw - 2 * m); };
    auto Y = [&](double v) {
      v = std::clamp(v, ylo, yhi);
      return oy + ph - m - (v - ylo) / (yhi - ylo) * (ph - 2 * m);
    };
    o << "<text x=\"" << ox + m << "\" y=\"" << oy + 12 << "\" font-weight=\"bold\">" << scenes[p]
      << ": " << title << "</text>\n";
    o << "<rect x=\"" << X(std::exp(xlo)) << "\" y=\"" << Y(yhi) << "\" width=\""
      << X(std::exp(xhi)) - X(std::exp(xlo)) << "\" height=\"" << Y(ylo) - Y(yhi)
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
    for (double v : {1 - goal, 1 + goal})
      o << "<line x1=\"" << X(std::exp(xlo)) << "\" x2=\"" << X(std::exp(xhi)) << "\" y1=\""
        << Y(v) << "\" y2=\"" << Y(v) << "\" stroke=\"#bbb\" stroke-dasharray=\"3,3\"/>\n";
    o << "<line x1=\"" << X(std::exp(xlo)) << "\" x2=\"" << X(std::exp(xhi)) << "\" y1=\"" << Y(1)
      << "\" y2=\"" << Y(1) << "\" stroke=\"#666\"/>\n";
    for (double v = ylo; v <= yhi + 1e-9; v += 0.1)
      o << "<text x=\"" << X(std::exp(xlo)) - 30 << "\" y=\"" << Y(v) + 4 << "\">" << fx(v, 2)
        << "</text>\n";
    for (int n : {5, 10, 20, 40})
      o << "<text x=\"" << X(n) - 6 << "\" y=\"" << Y(ylo) + 14 << "\">" << n << "</text>\n";
    o << "<text x=\"" << ox + pw / 2 - 40 << "\" y=\"" << Y(ylo) + 28
      << "\">rows across the depth</text>\n";
    std::map<std::pair<int, int>, std::vector<std::pair<int, double>>> lines;
    for (const TransferRow& r : rows)
      if (r.scene == scenes[p] && charted(r))
        lines[{static_cast<int>(r.policy), static_cast<int>(r.packing)}].push_back(
            {r.rows, r.ratio});
    for (auto& [k, pts] : lines) {
      std::sort(pts.begin(), pts.end());
      o << "<polyline fill=\"none\" stroke=\"" << colours[k.first % 4] << "\" stroke-width=\"1.5\""
        << (k.second ? std::string(" stroke-dasharray=\"") + dashes[k.second % 3] + "\"" : "")
        << " points=\"";
      for (const auto& [n, v] : pts) o << X(n) << "," << Y(v) << " ";
      o << "\"/>\n";
    }
  }
  const int lx = cols * pw + 10;
  for (int k = 0; k < 4; ++k)
    o << "<line x1=\"" << lx << "\" x2=\"" << lx + 30 << "\" y1=\"" << 40 + 16 * k << "\" y2=\""
      << 40 + 16 * k << "\" stroke=\"" << colours[k] << "\" stroke-width=\"2\"/><text x=\""
      << lx + 36 << "\" y=\"" << 44 + 16 * k << "\">" << calibration_name(static_cast<CalibrationPolicy>(k))
      << "</text>\n";
  for (int k = 0; k < 3; ++k)
    o << "<line x1=\"" << lx << "\" x2=\"" << lx + 30 << "\" y1=\"" << 120 + 16 * k << "\" y2=\""
      << 120 + 16 * k << "\" stroke=\"#333\"" << (k ? std::string(" stroke-dasharray=\"") +
                                                         dashes[k] + "\"" : "")
      << "/><text x=\"" << lx + 36 << "\" y=\"" << 124 + 16 * k << "\">"
      << packing_name(static_cast<Packing>(k)) << "</text>\n";
  o << "<text x=\"" << lx << "\" y=\"190\">dotted lines: " << fx(1 - goal, 2) << ", "
    << fx(1 + goal, 2) << "</text>\n</svg>\n";
  return o.str();
}

}  // namespace bbm::compare

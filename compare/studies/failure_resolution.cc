// DEM resolution (issue 14, `bbm study --failure resolution`): where the DEM stops resolving the
// beam. DEM/FEM of the midspan deflection, the midspan bottom-fibre window stress and the
// midspan moment against (a) rows across the depth for each packing at its Table 2 lambda,
// (b) slenderness L/h at 10 rows, (c) lambda at mesh 2 and 10 rows. Every point is compare_case
// itself (the same questions at the same places as `bbm run`), so each ratio carries the
// verdict of its two sides; the FEM of one body is solved once (the level cache) and asked again
// at each packing's particles.
#include <cmath>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "cases/errors.h"
#include "compare/compare.h"
#include "compare/studies/failure.h"
#include "compare/report/failure_svg.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "dem/policy.h"

namespace bbm::compare::failure {

namespace {

using nlohmann::json;

std::string fmt(double v, int prec = 4) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}


const std::vector<std::string>& metrics() {
  static const std::vector<std::string> m = {"uy_mid_mm", "sx_mid_bottom_mpa", "m_mid_knm"};
  return m;
}

}  // namespace

std::vector<ResolutionPoint> resolution_points(const std::string& sweep, bool quick) {
  std::vector<ResolutionPoint> pts;
  if (sweep == "rows") {
    const std::vector<int> rows = quick ? std::vector<int>{3, 6, 11}
                                        : std::vector<int>{2, 3, 4, 6, 8, 11, 16, 21, 30, 40};
    for (Packing k : {Packing::square, Packing::square_centered, Packing::hexagonal})
      for (int n : rows) pts.push_back({sweep, k, n, 6.0, dem::table2_lambda(k)});
  } else if (sweep == "slenderness") {
    const std::vector<double> lh = quick ? std::vector<double>{2, 6, 24}
                                         : std::vector<double>{2, 4, 6, 12, 24, 50, 100, 200};
    for (double x : lh)
      pts.push_back({sweep, Packing::square_centered, 10, x,
                     dem::table2_lambda(Packing::square_centered)});
  } else if (sweep == "lambda") {
    const std::vector<double> ls = quick ? std::vector<double>{0.35, 0.715, 1.5}
                                         : std::vector<double>{0.1, 0.2, 0.35, 0.5, 0.715, 1.0,
                                                               1.5, 2.0};
    for (double l : ls) pts.push_back({sweep, Packing::square_centered, 10, 6.0, l});
  } else {
    throw InputError("", "resolution", "unknown sweep \"" + sweep + "\"");
  }
  return pts;
}

void solve_resolution_point(ResolutionPoint& p, const std::string& fem_cache_dir) {
  Scene s = study_beam(p.slenderness, 1.0, 1.0 / p.rows);
  s.file = s.name = "fixed_beam_Lh" + fmt(p.slenderness);
  s.dem.packing = p.packing;
  s.dem.spacing = 1.0 / p.rows;
  s.dem.lambdas = {p.lambda};
  CompareOptions o;
  o.fem_cache_dir = fem_cache_dir;
  try {
    const CaseComparison c = compare_case(s, p.lambda, o);
    p.particles = static_cast<long>(c.dem.model.particles.size());
    for (const std::string& m : metrics()) {
      if (!c.ratios.count(m)) continue;
      ResolutionValue v;
      v.dem = c.dem_metrics.at(m);
      v.fem = c.fem.metrics.at(m).value;
      v.ratio = c.ratios.at(m);
      v.verdict = c.ratio_verdicts.at(m);
      p.values[m] = v;
    }
  } catch (const InputError& e) {
    p.refused = e.what();  // e.g. a packing that cannot be built at that spacing
  } catch (const MechanismError& e) {
    p.refused = e.what();
  } catch (const SolverError& e) {
    p.refused = e.what();
  }
}

namespace {

// One solved point of a sweep: its Markdown row, CSV lines and JSON, and its ratios added to
// the sweep's series (one per metric and packing).
void resolution_row(const char* name, ResolutionPoint& p, json& j, std::ostringstream& csv,
                    std::ostringstream& md, std::map<std::string, SvgSeries>& series) {
  const double x = std::string(name) == "rows"          ? p.rows
                   : std::string(name) == "slenderness" ? p.slenderness
                                                           : p.lambda;
  md << "| " << packing_name(p.packing) << " | " << fmt(x) << " | " << p.particles;
  json jp = {{"sweep", name}, {"packing", packing_name(p.packing)}, {"rows", p.rows},
             {"slenderness", p.slenderness}, {"lambda", p.lambda},
             {"particles", p.particles}, {"refused", p.refused}};
  for (const std::string& m : metrics()) {
    const auto it = p.values.find(m);
    if (it == p.values.end()) {
      md << " | -";
      csv << name << "," << packing_name(p.packing) << "," << p.rows << ","
          << p.slenderness << "," << p.lambda << "," << p.particles << "," << m
          << ",,,,,,\"" << p.refused << "\"\n";
      continue;
    }
    const ResolutionValue& v = it->second;
    md << " | " << fmt(v.ratio, 4) << " (" << status_name(v.verdict.status) << ")";
    csv << name << "," << packing_name(p.packing) << "," << p.rows << ","
        << p.slenderness << "," << p.lambda << "," << p.particles << "," << m << ","
        << v.dem << "," << v.fem << "," << v.ratio << "," << status_name(v.verdict.status)
        << "," << v.verdict.error_estimate << ",\n";
    jp["metrics"][m] = {{"dem", v.dem}, {"fem", v.fem}, {"ratio", v.ratio},
                        {"status", status_name(v.verdict.status)},
                        {"reason", v.verdict.reason}};
    SvgSeries& ser = series[m + " " + packing_name(p.packing)];
    ser.label = m + " " + packing_name(p.packing);
    ser.x.push_back(x);
    ser.y.push_back(v.ratio);
  }
  md << " |\n";
  j["points"].push_back(jp);
}

}  // namespace

int study_resolution(const std::string& dir, bool quick, std::ostream& out) {
  std::string cache;
  try {
    cache = default_fem_cache_dir();
  } catch (const InputError&) {
    cache.clear();  // no build folder: every FEM is solved (still correct, only slower)
  }
  json j;
  j["study"] = "resolution";
  j["scene"] = "fixed beam, clamped both ends, 250 kN/m on the top edge, h = 1 m, E = 30 GPa, "
               "nu = 0.25, plane stress; DEM/FEM at the same particles, windows and cuts";
  std::ostringstream csv, md;
  csv << "sweep,packing,rows,slenderness,lambda,particles,metric,dem,fem,ratio,status,"
         "error_estimate,refused\n";
  md << "### DEM resolution\n\nThe fixed beam (clamped both ends, uniform load, h = 1 m): DEM/FEM "
        "of the midspan deflection u_y, the midspan bottom-fibre window sigma_x and the midspan "
        "moment M, each with the status of the ratio (the weaker of its DEM and FEM sides). "
        "\"-\": no ratio (refused, or not asked).\n";
  std::vector<SvgPlot> plots;
  struct Sweep {
    const char* name;
    const char* axis;
    const char* title;
  };
  for (const Sweep& sw : {Sweep{"rows", "rows across the depth", "each packing at its Table 2 "
                                                                 "lambda, L/h = 6"},
                          Sweep{"slenderness", "L/h", "mesh 2, lambda 0.715, 10 rows"},
                          Sweep{"lambda", "lambda", "mesh 2, L/h = 6, 10 rows"}}) {
    std::vector<ResolutionPoint> pts = resolution_points(sw.name, quick);
    md << "\n**Against " << sw.axis << "** (" << sw.title << ")\n\n| packing | " << sw.axis
       << " | particles | u_y | sigma_x bottom | M |\n|---|---|---|---|---|---|\n";
    std::map<std::string, SvgSeries> series;
    for (ResolutionPoint& p : pts) {
      solve_resolution_point(p, cache);
      resolution_row(sw.name, p, j, csv, md, series);
    }
    SvgPlot plot;
    plot.title = std::string("DEM/FEM against ") + sw.axis;
    plot.xlabel = sw.axis;
    plot.ylabel = "DEM / FEM";
    plot.logy = false;
    for (auto& [k, ser] : series) plot.series.push_back(ser);
    plots.push_back(plot);
  }
  write_study(dir, "resolution", j, csv.str(), svg_plots(plots), md.str(), out);
  out << md.str();
  return 0;
}

}  // namespace bbm::compare::failure

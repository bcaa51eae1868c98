// `bbm study --failure NAME`: runs the failure studies (compare/studies/failure.h) and writes, for each,
// NAME.json and NAME.csv (atomically), NAME.svg (compare/report/failure_svg.h), NAME.md (its part of
// the README's "Where the methods fail") and, where matplotlib is installed, NAME.png from
// compare/report/failure_charts.py.
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "cases/errors.h"
#include "compare/compare.h"
#include "compare/studies/failure.h"
#include "compare/report/failure_svg.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "fem_reference/fem.h"
#include "fem_reference/stack.h"

namespace bbm::compare::failure {

std::string draw_chart_png(const std::string& json_path, const std::string& png_path) {
  const std::string src = source_dir_of_build(build_dir_of_executable());
  if (src.empty()) return "PNG skipped: no source folder to find compare/report/failure_charts.py";
  const std::string cmd = "/usr/bin/python3 " + src + "/compare/report/failure_charts.py " +
                          json_path + " " + png_path + " > /dev/null 2>&1";
  if (std::system(cmd.c_str()) == 0) return "";
  return "PNG skipped: compare/report/failure_charts.py failed (python3-matplotlib missing?); the SVG "
         "is drawn without it";
}

void write_study(const std::string& dir, const std::string& name, const nlohmann::json& j,
                 const std::string& csv, const std::string& svg, const std::string& md,
                 std::ostream& out) {
  const std::string base = dir + "/" + name + ".";
  write_file_atomic(base + "json", j.dump(1) + "\n");
  write_file_atomic(base + "csv", csv);
  write_file_atomic(base + "svg", svg);
  write_file_atomic(base + "md", md);
  const std::string png = draw_chart_png(base + "json", base + "png");
  out << "  wrote " << base << "json, .csv, .svg, .md" << (png.empty() ? ", .png" : "") << "\n";
  if (!png.empty()) out << "  " << png << "\n";
}

namespace {

using nlohmann::json;

std::string fmt(double v, int prec = 4) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}


struct Files {
  std::string dir, name;
  std::string path(const std::string& ext) const { return dir + "/" + name + "." + ext; }
};

void write_all(const Files& f, const json& j, const std::string& csv, const std::string& svg,
               const std::string& md, std::ostream& out) {
  write_study(f.dir, f.name, j, csv, svg, md, out);
}

// ---- stability ----------------------------------------------------------------------------------

// The damping rows of the map: alpha / alpha_opt with no beta, then beta / beta_ref at alpha_opt.
struct Damp {
  double a, b;
};

// One integrator's outcome map over dt / dt_crit and the damping rows; each point also goes
// into the JSON and the CSV.
SvgMap stability_map(const ExplicitCase& c, dem::Integrator sch, const std::vector<double>& dts,
                     const std::vector<Damp>& damps, long max_steps, json& j,
                     std::ostringstream& csv) {
  SvgMap m;
  m.title = std::string(dem::integrator_name(sch)) + ": outcome (steps)";
  m.xlabel = "dt / dt_crit (dt_crit of each row's damping)";
  for (double r : dts) m.columns.push_back(fmt(r, 3));
  m.line_after_column = 0;
  for (size_t k = 0; k < dts.size(); ++k)
    if (dts[k] < 1.0) m.line_after_column = k + 1;
  m.line_label = "predicted boundary";
  for (const Damp& d : damps) {
    m.rows.push_back("a/a_opt " + fmt(d.a, 2) + ", b/b_ref " + fmt(d.b, 2));
    m.fill.emplace_back();
    m.text.emplace_back();
    for (double r : dts) {
      const StabilityPoint p = stability_point(c, sch, r, d.a, d.b, max_steps);
      const char* oc = p.outcome == dem::Outcome::converged ? "converged"
                       : p.outcome == dem::Outcome::unstable ? "unstable"
                                                            : "stalled";
      j["points"].push_back({{"integrator", dem::integrator_name(sch)},
                             {"alpha_ratio", d.a}, {"beta_ratio", d.b}, {"dt_ratio", r},
                             {"dt_s", p.dt}, {"dt_crit_s", p.dt_crit}, {"outcome", oc},
                             {"steps", p.steps}, {"residual", finite_or_null(p.residual)},
                             {"predicted_radius", finite_or_null(p.predicted_radius)},
                             {"measured_growth", finite_or_null(p.measured_growth)}});
      csv << dem::integrator_name(sch) << "," << d.a << "," << d.b << "," << r << "," << p.dt
          << "," << p.dt_crit << "," << oc << "," << p.steps << "," << p.residual << ","
          << p.predicted_radius << "," << p.measured_growth << "\n";
      m.fill.back().push_back(p.outcome == dem::Outcome::converged ? "#9fd89f"
                              : p.outcome == dem::Outcome::unstable ? "#f08080"
                                                                    : "#c8c8c8");
      m.text.back().push_back(p.outcome == dem::Outcome::unstable
                                  ? "x" + std::to_string(p.steps)
                                  : std::to_string(p.steps));
    }
  }
  return m;
}

// The observed boundary by bisection against the predicted one (ratio 1), three dampings each,
// as rows of the Markdown table and into the JSON.
void boundary_rows(const ExplicitCase& c, bool quick, long max_steps, json& j,
                   std::ostringstream& md) {
  const struct {
    dem::Integrator s;
    double b;
  } bset[] = {{dem::Integrator::central_difference, 0.0},
              {dem::Integrator::central_difference, 0.5},
              {dem::Integrator::central_difference, 2.0},
              {dem::Integrator::printed_eq2_4, 1.0},
              {dem::Integrator::printed_eq2_4, 2.0},
              {dem::Integrator::printed_eq2_4, 4.0}};
  for (const auto& k : bset) {
    const Boundary b = observed_boundary(c, k.s, 1.0, k.b, 0.9, 1.1, quick ? 5 : 7, max_steps);
    const StabilityPoint up = stability_point(c, k.s, 1.02, 1.0, k.b, max_steps);
    j["boundaries"].push_back({{"integrator", dem::integrator_name(k.s)}, {"alpha_ratio", 1.0},
                               {"beta_ratio", k.b}, {"dt_crit_s", up.dt_crit},
                               {"observed_lo", b.lo}, {"observed_hi", b.hi},
                               {"growth_measured", finite_or_null(up.measured_growth)},
                               {"growth_predicted", up.predicted_radius}});
    md << "| " << dem::integrator_name(k.s) << " | 1 | " << k.b << " | " << fmt(up.dt_crit)
       << " | " << fmt(b.lo) << " to " << fmt(b.hi) << " | " << fmt(up.measured_growth, 5)
       << " / " << fmt(up.predicted_radius, 5) << " |\n";
  }
}

int study_stability(const Files& f, bool quick, std::ostream& out) {
  // The scene: the fixed beam, mesh 2, spacing 0.1 (quick: 2 x 0.5 m).
  const Scene s = quick ? study_beam(2.0, 0.5, 0.1) : study_beam(6.0, 1.0, 0.1);
  const ExplicitCase c = explicit_case(s);
  const long max_steps = quick ? 5000 : 15000;
  const std::vector<double> dts = quick ? std::vector<double>{0.5, 0.98, 1.02, 1.5}
                                        : std::vector<double>{0.25, 0.5, 0.9, 0.98, 1.02, 1.1,
                                                              2.0};
  std::vector<Damp> damps;
  for (double a : quick ? std::vector<double>{0, 1, 8} : std::vector<double>{0, 0.1, 1, 2, 8})
    damps.push_back({a, 0.0});
  for (double b : quick ? std::vector<double>{1} : std::vector<double>{0.5, 2, 8})
    damps.push_back({1.0, b});
  json j;
  j["study"] = "stability";
  j["scene"] = {{"width_m", s.geometry.width}, {"height_m", s.geometry.height},
                {"spacing_m", s.dem.spacing}, {"packing", "square_centered"},
                {"particles", c.model.particles.size()}};
  j["omega_min"] = c.spectrum.omega_min;
  j["omega_max"] = c.spectrum.omega_max;
  j["alpha_opt"] = c.alpha_opt;
  j["beta_ref"] = c.beta_ref;
  j["max_steps"] = max_steps;
  j["optimal_steps"] = dem::optimal_steps(c.spectrum.omega_min, c.spectrum.omega_max, 1e-6);
  std::ostringstream csv;
  csv << "integrator,alpha_ratio,beta_ratio,dt_ratio,dt_s,dt_crit_s,outcome,steps,residual,"
         "predicted_radius,measured_growth\n";
  std::vector<SvgMap> maps;
  for (dem::Integrator sch : {dem::Integrator::central_difference, dem::Integrator::printed_eq2_4})
    maps.push_back(stability_map(c, sch, dts, damps, max_steps, j, csv));
  std::ostringstream md;
  md << "### Explicit stability\n\n"
     << "Fixed beam " << s.geometry.width << " x " << s.geometry.height << " m, mesh 2, spacing "
     << s.dem.spacing << " m (" << c.model.particles.size() << " particles), omega_min = "
     << fmt(c.spectrum.omega_min) << ", omega_max = " << fmt(c.spectrum.omega_max)
     << " 1/s, N_opt = " << fmt(j["optimal_steps"].get<double>()) << " steps to 1e-6.\n\n"
     << "| integrator | alpha/alpha_opt | beta/beta_ref | predicted dt_crit [s] | observed "
        "boundary / predicted | growth per step at 1.02 dt_crit: measured / predicted |\n"
     << "|---|---|---|---|---|---|\n";
  boundary_rows(c, quick, max_steps, j, md);
  md << "\nStalled: `max_steps` = " << max_steps << " reached above the tolerance (the run "
     << "exits 3 in `bbm run`); unstable: stopped by the detector at the step shown.\n";
  write_all(f, j,  csv.str(),
            svg_maps(maps, "green: converged (steps); grey: stalled at max_steps; red: stopped "
                           "as unstable (x step); dashed: the proven boundary dt = dt_crit"),
            md.str(), out);
  out << md.str();
  return 0;
}

// ---- locking ------------------------------------------------------------------------------------

double uy_mid(const Scene& s, int degree, int level, bool plane_strain, std::string* refused) {
  fem::SolveOptions o;
  o.degree = degree;
  o.plane_strain = plane_strain;
  try {
    return fem::stack::solve_level(s, level, o).sampler.displacement(0.5 * s.geometry.width,
                                                               0.5 * s.geometry.height)[1];
  } catch (const SolverError& e) {
    if (refused) *refused = e.what();
    return NAN;
  }
}

// What the locking study writes: the JSON, the CSV, the Markdown and the plots.
struct LockingOut {
  json j;
  std::ostringstream csv, md;
  std::vector<SvgPlot> plots;
};

// Shear locking: the fixed beam at L/h = 6, 24, 100.
void shear_locking(bool quick, LockingOut& out) {
  for (double slender : quick ? std::vector<double>{6, 24} : std::vector<double>{6, 24, 100}) {
    Scene s = study_beam(slender, 1.0, 0.1);
    // The finest reference the direct solve accepts (at L/h = 100 Q4 is refused: its backward
    // error exceeds 1e-8, a solver limit recorded in the rows).
    std::string why;
    double ref = NAN;
    int ref_deg = 4, ref_level = 0;
    for (const auto& [d, l] : std::vector<std::pair<int, int>>{
             {4, slender > 50 ? 1 : 3}, {4, 0}, {3, 2}, {3, 1}, {3, 0}}) {
      ref = uy_mid(s, d, l, false, &why);
      ref_deg = d, ref_level = l;
      if (std::isfinite(ref)) break;
    }
    SvgPlot p;
    p.title = "shear locking, L/h = " + fmt(slender);
    p.xlabel = "DOFs";
    p.ylabel = "|u_y - ref| / |ref| at the centre";
    json jl = {{"slenderness", slender}, {"reference", finite_or_null(ref)},
               {"reference_degree", ref_deg}, {"reference_level", ref_level}};
    out.md << "L/h = " << slender << " (reference Q" << ref_deg << " level " << ref_level << ": " << fmt(ref * 1e3, 6)
       << " mm):";
    for (int deg = 1; deg <= 4; ++deg) {
      SvgSeries ser;
      ser.label = "Q" + std::to_string(deg) + ", L/h " + fmt(slender);
      for (int l = 0; l <= (slender > 50 ? 1 : 3); ++l) {
        if (deg >= ref_deg && l >= ref_level) break;
        std::string refused;
        const double v = uy_mid(s, deg, l, false, &refused);
        const double dofs = FemSettings::dofs_at(s.geometry, deg, l);
        const double err = std::abs(v / ref - 1.0);
        jl["rows"].push_back({{"degree", deg}, {"level", l}, {"dofs", dofs},
                              {"uy_mid_m", finite_or_null(v)}, {"error_rel", finite_or_null(err)},
                              {"refused", refused}});
        out.csv << "shear," << slender << ",0.25,0," << deg << "," << l << "," << dofs << "," << v
            << "," << err << "," << (refused.empty() ? "" : "refused") << "\n";
        ser.x.push_back(dofs);
        ser.y.push_back(err);
        if (l == 0) out.md << " Q" << deg << " " << fmt(v / ref, 4);
      }
      p.series.push_back(ser);
    }
    out.md << " (level 0 / reference; Q1's closed form " << fmt(q1_locking_ratio(1.0, 0.25, false), 4)
       << ")\n\n";
    out.j["shear"].push_back(jl);
    out.plots.push_back(p);
  }
}

// Volumetric locking: plane strain, L/h = 6, level 2, nu -> 0.4999.
void volumetric_locking(bool quick, LockingOut& out) {
  Scene s = study_beam(6.0, 1.0, 0.1);
  SvgPlot p;
  p.title = "volumetric locking, plane strain, L/h = 6, level 2";
  p.xlabel = "0.5 - nu";
  p.ylabel = "|u_y - ref| / |ref|";
  out.md << "Plane strain, L/h = 6, level 2 against Q4 level 3 (ratio to the reference):\n\n"
     << "| nu | Q1 | Q2 | Q3 | Q4 l2 |\n|---|---|---|---|---|\n";
  std::vector<SvgSeries> ser(4);
  for (int d = 0; d < 4; ++d) ser[d].label = "Q" + std::to_string(d + 1);
  for (double nu : quick ? std::vector<double>{0.3, 0.499}
                         : std::vector<double>{0.3, 0.45, 0.49, 0.499, 0.4999}) {
    s.material.poisson = nu;
    std::string why;
    const double ref = uy_mid(s, 4, 3, true, &why);
    out.md << "| " << nu;
    for (int deg = 1; deg <= 4; ++deg) {
      std::string refused;
      const double v = uy_mid(s, deg, 2, true, &refused);
      const double err = std::abs(v / ref - 1.0);
      out.j["volumetric"].push_back({{"poisson", nu}, {"degree", deg}, {"level", 2},
                                 {"uy_mid_m", finite_or_null(v)},
                                 {"reference", finite_or_null(ref)},
                                 {"error_rel", finite_or_null(err)},
                                 {"refused", refused.empty() ? why : refused}});
      out.csv << "volumetric,6," << nu << ",1," << deg << ",2,"
          << FemSettings::dofs_at(s.geometry, deg, 2) << "," << v << "," << err << ","
          << (refused.empty() && why.empty() ? "" : "refused") << "\n";
      ser[deg - 1].x.push_back(0.5 - nu);
      ser[deg - 1].y.push_back(err);
      out.md << " | " << (std::isfinite(v / ref) ? fmt(v / ref, 4) : "refused");
    }
    out.md << " |\n";
  }
  p.series = ser;
  out.plots.push_back(p);
}

// The suite's own error estimate against the true error (its honesty), through the verdicts.
void locking_honesty(bool quick, LockingOut& out) {
  out.md << "\nThe FEM study's own estimate of the centre deflection against its true error (Q4 "
        "level 4 reference):\n\n| L/h | degree | status | estimate / true error |\n|---|---|---|---|\n";
  for (double slender : quick ? std::vector<double>{6} : std::vector<double>{6, 24}) {
    Scene s = study_beam(slender, 1.0, 0.1);
    const double ref = uy_mid(s, 4, 4, false, nullptr) * 1e3;  // finer than any study level
    for (int deg = 1; deg <= 4; ++deg) {
      s.fem.degree = deg;
      s.fem.refinements = deg == 1 ? 5 : 4;
      s.fem.refinements_given = true;
      CompareOptions o;
      o.run_dem = false;
      const CaseComparison cc = compare_case(s, s.dem.lambda(), o);
      const auto it = cc.fem_verdicts.find("uy_mid_mm");
      if (it == cc.fem_verdicts.end() || !cc.fem.metrics.count("uy_mid_mm")) continue;
      const double value = cc.fem.metrics.at("uy_mid_mm").value;
      const double truth = std::abs(value - ref);
      const double honesty = it->second.error_estimate / truth;
      out.j["honesty"].push_back({{"slenderness", slender}, {"degree", deg},
                              {"status", status_name(it->second.status)},
                              {"estimate_mm", finite_or_null(it->second.error_estimate)},
                              {"true_error_mm", truth},
                              {"estimate_over_true", finite_or_null(honesty)}});
      out.csv << "honesty," << slender << ",0.25,0," << deg << ",,," << value * 1e-3 << ","
          << truth / std::abs(ref) << "," << status_name(it->second.status) << "\n";
      out.md << "| " << slender << " | " << deg << " | " << status_name(it->second.status) << " | "
         << (std::isfinite(honesty) ? fmt(honesty, 3) : "-") << " |\n";
    }
  }
}

int study_locking(const Files& f, bool quick, std::ostream& out) {
  LockingOut lo;
  lo.j["study"] = "locking";
  lo.csv << "kind,slenderness,poisson,plane_strain,degree,level,dofs,uy_mid_m,error_rel,note\n";
  lo.md << "### FEM locking\n\nDeflection at the centre, relative error against a Q4 reference, "
           "one cell deep at level 0 (square cells).\n\n";
  shear_locking(quick, lo);
  volumetric_locking(quick, lo);
  locking_honesty(quick, lo);
  write_all(f, lo.j, lo.csv.str(), svg_plots(lo.plots), lo.md.str(), out);
  out << lo.md.str();
  return 0;
}

// ---- corner -------------------------------------------------------------------------------------

// The DEM's corner extreme against the particle spacing (failure_corner.cc): rows in the JSON
// ("dem_rows"), NAME_dem.csv, a table in the Markdown; returns the chart of DEM and FEM.
SvgPlot dem_corner_section(bool quick, json& j, std::ostringstream& md, const Files& f) {
  const DemCornerSeries c = dem_corner_series(
      quick ? std::vector<double>{0.1, 0.05, 0.025}
            : std::vector<double>{0.1, 0.05, 0.025, 0.0125, 0.00625});
  std::ostringstream csv;
  csv << "spacing_m,particles,x,y,dem_window_mpa,fem_window_mpa,fem_status,dem_over_fem,"
         "dem_disc_mpa,fem_disc_mpa,fem_dofs,dem_value_exponent,ratio_exponent,"
         "fem_difference_exponent,refused\n";
  md << "\n**The DEM's extreme in particle size.** The same block, mesh 2, lambda 0.715: the "
        "DEM's sigma_xx maximum (the corner particle's window) against the spacing d, beside "
        "the FEM (Q3, Kelly-adaptive, 8 steps) averaged over the same window. Both grow without "
        "bound; what is asked is whether at the same rate. Per halving of d: the DEM's growth "
        "as an exponent (log2 of the ratio of successive values; it equals 1 - lambda only once "
        "the regular part is negligible), the change of DEM/FEM (the DEM's exponent minus the "
        "FEM's), and the FEM's exponent from successive differences (regular part cancelled).\n\n"
        "| d [m] | particles | DEM [MPa] | FEM same window [MPa] (status) | DEM/FEM (status) | DEM "
        "exponent | DEM - FEM exponent | FEM exponent (differences) |\n"
        "|---|---|---|---|---|---|---|---|\n";
  SvgPlot pd;
  pd.title = "DEM corner window vs FEM at the same window";
  pd.xlabel = "particle spacing d [m]";
  pd.ylabel = "sigma_xx [MPa]";
  SvgSeries sd, sf;
  sd.label = "DEM";
  sf.label = "FEM at the DEM's window";
  for (size_t k = 0; k < c.points.size(); ++k) {
    const DemCornerPoint& p = c.points[k];
    const double ve = k ? c.dem_value_exponent[k - 1] : NAN;
    const double re = k ? c.ratio_exponent[k - 1] : NAN;
    const double fe = k ? c.fem_difference_exponent[k - 1] : NAN;
    const std::string st = status_name(p.fem_verdict.status);
    csv << p.spacing << "," << p.particles << "," << p.at.x << "," << p.at.y << "," << p.dem
        << "," << p.fem << "," << st << "," << p.dem / p.fem << "," << p.dem_disc << ","
        << p.fem_disc << "," << p.fem_dofs << "," << ve << "," << re << "," << fe << ",\""
        << p.refused << "\"\n";
    j["dem_rows"].push_back(
        {{"spacing_m", p.spacing}, {"particles", p.particles}, {"x", finite_or_null(p.at.x)},
         {"y", finite_or_null(p.at.y)}, {"dem_window_mpa", finite_or_null(p.dem)},
         {"fem_window_mpa", finite_or_null(p.fem)}, {"fem_status", st},
         {"fem_reason", p.fem_verdict.reason},
         {"ratio_status", status_name(p.ratio_verdict.status)}, {"dem_disc_mpa", finite_or_null(p.dem_disc)},
         {"fem_disc_mpa", finite_or_null(p.fem_disc)}, {"fem_dofs", p.fem_dofs},
         {"dem_value_exponent", finite_or_null(ve)}, {"ratio_exponent", finite_or_null(re)},
         {"fem_difference_exponent", finite_or_null(fe)}, {"refused", p.refused}});
    const auto cell = [](double v, int prec) { return std::isfinite(v) ? fmt(v, prec) : "-"; };
    md << "| " << fmt(p.spacing) << " | " << p.particles << " | " << cell(p.dem, 4) << " | "
       << cell(p.fem, 4) << " (" << st << ") | " << cell(p.dem / p.fem, 4) << " ("
       << status_name(p.ratio_verdict.status) << ") | "
       << cell(ve, 3) << " | " << cell(re, 3) << " | " << cell(fe, 3) << " |\n";
    if (std::isfinite(p.dem)) sd.x.push_back(p.spacing), sd.y.push_back(p.dem);
    if (std::isfinite(p.fem)) sf.x.push_back(p.spacing), sf.y.push_back(p.fem);
  }
  md << "\nWilliams: 1 - lambda = " << fmt(c.williams, 4)
     << ". The FEM's window values are the finest adaptive level's, with its own verdict: a "
        "window at a singular corner is integrable but the study cannot bound it there, so it "
        "is undetermined, never converged.\n";
  pd.series = {sd, sf};
  write_file_atomic(f.dir + "/" + f.name + "_dem.csv", csv.str());
  return pd;
}

int study_corner(const Files& f, bool quick, std::ostream& out) {
  Scene s = study_beam(2.0, 1.0, 0.1);
  s.supports[static_cast<int>(Edge::right)] = SupportKind::none;
  json j;
  j["study"] = "corner";
  j["scene"] = "2 x 1 m block, left edge clamped, 250 kN/m on the top edge, nu = 0.25, plane "
               "stress; sigma_xx at the clamped-free corner (0, 1)";
  j["williams_lambda"] = williams_exponent(0.25, false);
  std::ostringstream csv, md;
  csv << "degree,level,h_m,sx_pa,observed_exponent,williams_exponent\n";
  SvgPlot pv, pe;
  pv.title = "clamped-free corner: sigma_xx there";
  pv.xlabel = "h [m]";
  pv.ylabel = "sigma_xx [MPa]";
  pe.title = "observed 1 - lambda (successive differences)";
  pe.xlabel = "h [m]";
  pe.ylabel = "1 - lambda";
  pe.logy = false;
  md << "### Corner singularity\n\nsigma_xx at the clamped-free corner of a 2 x 1 m block "
        "(clamped left edge, load on top; nu = 0.25, plane stress): Williams' exponent of the "
        "90-degree clamped-free corner, lambda = "
     << fmt(williams_exponent(0.25, false)) << ", so sigma ~ r^" << fmt(williams_exponent(0.25, false) - 1)
     << ".\n\n| degree | h [m] | sigma_xx [MPa] | observed 1 - lambda | Williams |\n"
        "|---|---|---|---|---|\n";
  for (int deg : quick ? std::vector<int>{3} : std::vector<int>{2, 3}) {
    const CornerSeries c = corner_series(s, deg, 1, quick ? 5 : 6);
    SvgSeries sv, se;
    sv.label = se.label = "Q" + std::to_string(deg);
    for (size_t k = 0; k < c.sx.size(); ++k) {
      const double e = k >= 2 ? c.exponent[k - 2] : NAN;
      csv << deg << "," << c.levels[k] << "," << c.h[k] << "," << c.sx[k] << "," << e << ","
          << c.williams << "\n";
      j["rows"].push_back({{"degree", deg}, {"level", c.levels[k]}, {"h_m", c.h[k]},
                           {"sx_pa", c.sx[k]}, {"observed_exponent", finite_or_null(e)},
                           {"williams_exponent", c.williams}});
      sv.x.push_back(c.h[k]);
      sv.y.push_back(c.sx[k] * 1e-6);
      if (std::isfinite(e)) se.x.push_back(c.h[k]), se.y.push_back(e);
      md << "| Q" << deg << " | " << fmt(c.h[k]) << " | " << fmt(c.sx[k] * 1e-6) << " | "
         << (std::isfinite(e) ? fmt(e, 3) : "-") << " | " << fmt(c.williams, 4) << " |\n";
    }
    pv.series.push_back(sv);
    pe.series.push_back(se);
  }
  SvgSeries w;
  w.label = "Williams 1 - lambda";
  w.dashed = true;
  w.x = {pe.series.front().x.front(), pe.series.front().x.back()};
  w.y = {1 - williams_exponent(0.25, false), 1 - williams_exponent(0.25, false)};
  pe.series.push_back(w);
  SvgPlot pd = dem_corner_section(quick, j, md, f);
  write_all(f, j, csv.str(), svg_plots({pv, pe, pd}), md.str(), out);
  out << md.str();
  return 0;
}

}  // namespace

Scene study_beam(double width, double height, double spacing) {
  Scene s;
  s.file = s.name = "fixed_beam_" + fmt(width / height) + "x1";
  s.geometry = {width, height, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.supports[static_cast<int>(Edge::left)] = SupportKind::fixed;
  s.supports[static_cast<int>(Edge::right)] = SupportKind::fixed;
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, -250e3}, false};
  s.dem.packing = Packing::square_centered;
  s.dem.spacing = spacing;
  s.dem.lambdas = {0.715};
  s.analytic = AnalyticKind::fixed_beam_uniform;
  return s;
}

const std::vector<std::string>& failure_study_names() {
  static const std::vector<std::string> names = {"stability", "locking", "corner", "resolution",
                                                  "solver"};
  return names;
}

int run_failure_study(const std::string& name, const std::string& out_dir, bool quick,
                      std::ostream& out) {
  std::vector<std::string> todo;
  if (name == "all") todo = failure_study_names();
  for (const std::string& n : failure_study_names())
    if (n == name) todo = {n};
  if (todo.empty()) {
    std::string known;
    for (const std::string& n : failure_study_names()) known += n + ", ";
    throw InputError("command line", "--failure",
                     "unknown study \"" + name + "\" (expected one of " + known + "all)");
  }
  ensure_dir(out_dir);
  for (const std::string& n : todo) {
    out << "study " << n << (quick ? " (quick)" : "") << "\n";
    const Files f{out_dir, n};
    if (n == "stability") study_stability(f, quick, out);
    if (n == "locking") study_locking(f, quick, out);
    if (n == "corner") study_corner(f, quick, out);
    if (n == "resolution") study_resolution(out_dir, quick, out);
    if (n == "solver") study_solver(out_dir, quick, out);
  }
  return 0;
}

}  // namespace bbm::compare::failure

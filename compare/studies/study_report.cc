// The study's outputs (compare/studies/study.h): the cheapest model per threshold, scaling fits,
// study.json, study.csv and report.md.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "compare/report/report.h"
#include "compare/studies/scaling.h"
#include "compare/studies/study.h"

namespace bbm::compare {

namespace {

const double kThresholds[] = {0.10, 0.05, 0.02, 0.01};

std::string method_of(const StudyPoint& p) {
  return p.method == "fem" ? "FEM" : p.solver == "explicit" ? "DEM explicit" : "DEM static";
}

std::string fixed(double v, int prec) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

std::string ms(double s) {
  if (!std::isfinite(s)) return "-";
  return s < 0.01 ? fixed(s * 1e3, 2) + " ms" : s < 1 ? fixed(s * 1e3, 0) + " ms" : fixed(s, 2) + " s";
}

const PointError* error_in(const StudyPoint& p, const std::string& k) {
  for (const PointError& e : p.errors)
    if (e.metric == k) return &e;
  return nullptr;
}

nlohmann::json num(double v) { return finite_or_null(v); }

nlohmann::json error_json(const PointError& e) {
  return {{"metric", e.metric},
          {"value", num(e.value)},
          {"reference", num(e.reference)},
          {"reference_verdict", verdict_json(e.reference_verdict)},
          {"reference_rel_error", num(e.reference_rel)},
          {"signed_rel_error", num(e.signed_rel)},
          {"closed_form", num(e.closed_form)},
          {"closed_form_rel_error", num(e.closed_form_rel)}};
}

}  // namespace

std::string point_label(const StudyPoint& p) {
  std::ostringstream o;
  if (p.method == "fem") {
    o << "FEM Q" << p.degree << " level " << p.level;
    if (p.dofs) o << " (" << p.dofs << " DOFs)";
  } else {
    o << "DEM " << p.solver << " " << p.packing << " " << p.rows << " rows";
    if (p.particles) o << " (" << p.particles << " particles)";
    o << " lambda " << p.lambda;
  }
  return o.str();
}

bool reaches(const PointError& e, double x) {
  if (!std::isfinite(e.signed_rel) || !std::isfinite(e.reference_rel)) return false;
  return std::abs(e.signed_rel) + e.reference_rel <= x;
}

namespace {

// The same model at a finer size: the DEM of the same packing, solver and lambda with more
// rows; the FEM of the same degree on a higher level.
bool finer_in_series(const StudyPoint& a, const StudyPoint& b) {
  if (a.method != b.method) return false;
  if (a.method == "fem") return a.degree == b.degree && b.level > a.level;
  return a.packing == b.packing && a.solver == b.solver && a.lambda == b.lambda && b.rows > a.rows;
}

}  // namespace

bool reaches_and_stays(const SceneStudy& st, size_t i, const std::string& k, double x) {
  const PointError* e = error_in(st.points[i], k);
  if (!e || !reaches(*e, x)) return false;
  for (const StudyPoint& q : st.points) {
    if (q.status != "ok" || !finer_in_series(st.points[i], q)) continue;
    const PointError* f = error_in(q, k);
    if (f && !reaches(*f, x)) return false;
  }
  return true;
}

void find_cheapest(SceneStudy& st) {
  st.cheapest.clear();
  for (const char* method : {"DEM static", "DEM explicit", "FEM"})
    for (const std::string& k : st.metrics)
      for (double x : kThresholds) {
        Cheapest c{method, k, x, -1, ""};
        bool any = false, bar = false;
        for (size_t i = 0; i < st.points.size(); ++i) {
          const StudyPoint& p = st.points[i];
          if (p.status != "ok" || method_of(p) != method) continue;
          const PointError* e = error_in(p, k);
          if (!e) continue;
          any = true;
          bar |= std::isfinite(e->reference_rel);
          if (!reaches_and_stays(st, i, k, x)) continue;
          if (c.point < 0 || p.wall.median < st.points[c.point].wall.median)
            c.point = static_cast<int>(i);
        }
        if (c.point < 0)
          c.why_none = !any   ? "not swept"
                       : !bar ? "none: the reference has no error bar (singular, not converged "
                                "or undetermined)"
                              : "none within the sweep";
        st.cheapest.push_back(c);
      }
}

void fit_scaling(SceneStudy& st) {
  st.fits.clear();
  // Series: static DEM per packing against particles; explicit DEM per step and to convergence
  // against particles; FEM per degree against DOFs. Points under 1 ms are left out: there the
  // fixed costs of a run (allocation, the packing's set-up) hide the growth with size.
  std::map<std::string, std::vector<std::pair<double, double>>> series;
  std::map<std::string, std::string> size_of;
  for (const StudyPoint& p : st.points) {
    if (p.status != "ok" || !std::isfinite(p.wall.median)) continue;
    if (p.method == "fem") {
      const std::string k = "FEM Q" + std::to_string(p.degree) + " per level";
      series[k].push_back({static_cast<double>(p.dofs), p.wall.median});
      size_of[k] = "dofs";
    } else if (p.solver == "static") {
      const std::string k = "DEM static " + p.packing;
      series[k].push_back({static_cast<double>(p.particles), p.wall.median});
      size_of[k] = "particles";
    } else {
      const std::string a = "DEM explicit " + p.packing + " to convergence";
      const std::string b = "DEM explicit " + p.packing + " per step";
      series[a].push_back({static_cast<double>(p.particles), p.wall.median});
      if (p.steps > 0 && std::isfinite(p.integration_s))
        series[b].push_back({static_cast<double>(p.particles), p.integration_s / p.steps});
      size_of[a] = size_of[b] = "particles";
    }
  }
  for (const auto& [name, pts] : series) {
    std::vector<std::pair<double, double>> kept;
    for (const auto& [x, y] : pts) {
      if (!(y >= 1e-3) && name.find("per step") == std::string::npos) continue;
      if (!(x > 0) || !(y > 0)) continue;
      kept.emplace_back(x, y);
    }
    const int n = static_cast<int>(kept.size());
    st.fits.push_back({name, size_of[name], n >= 3 ? loglog_slope(kept) : NAN, n});
  }
}

std::string cheapest_md(const SceneStudy& st) {
  std::ostringstream o;
  o << "Cheapest model that reaches 10 / 5 / 2 / 1 % (a point reaches x % when |error| plus the "
       "reference's own error bar is at most x % there and at every finer size of its series in "
       "the sweep: an error that crosses the reference on its way elsewhere has not converged; "
       "warm wall time, median of the repetitions; the signed error beside it):\n\n"
       "| method | metric | 10 % | 5 % | 2 % | 1 % |\n|---|---|---|---|---|---|\n";
  std::map<std::pair<std::string, std::string>, std::vector<const Cheapest*>> rows;
  std::vector<std::pair<std::string, std::string>> order;
  for (const Cheapest& c : st.cheapest) {
    const auto key = std::make_pair(c.method, c.metric);
    if (!rows.count(key)) order.push_back(key);
    rows[key].push_back(&c);
  }
  for (const auto& key : order) {
    bool swept = false;
    for (const Cheapest* c : rows[key]) swept |= c->why_none != "not swept";
    if (!swept) continue;
    o << "| " << key.first << " | " << key.second << " |";
    for (const Cheapest* c : rows[key]) {
      if (c->point < 0) {
        o << " " << c->why_none << " |";
        continue;
      }
      const StudyPoint& p = st.points[c->point];
      const PointError* e = error_in(p, c->metric);
      std::string what = p.method == "fem"
                             ? "Q" + std::to_string(p.degree) + " L" + std::to_string(p.level) +
                                   " (" + std::to_string(p.dofs) + " DOFs)"
                             : p.packing + " " + std::to_string(p.rows) + " rows (" +
                                   std::to_string(p.particles) + ")";
      o << " " << what << ", " << ms(p.wall.median) << ", " << std::showpos
        << fixed(100 * e->signed_rel, 2) << std::noshowpos << " % |";
    }
    o << "\n";
  }
  return o.str();
}

namespace {

// One point of a sweep: what it is, its cost and its errors against the reference.
nlohmann::json point_json(const StudyPoint& p) {
  nlohmann::json q = {{"method", p.method},
                      {"label", point_label(p)},
                      {"status", p.status},
                      {"wall_s", {{"median", num(p.wall.median)},
                                  {"min", num(p.wall.min)},
                                  {"max", num(p.wall.max)},
                                  {"repetitions", p.wall.repetitions}}},
                      {"peak_rss_mib", num(p.peak_rss_mib)},
                      {"model_mib", num(p.model_mib)}};
  if (!p.note.empty()) q["note"] = p.note;
  if (p.method == "dem") {
    q["packing"] = p.packing;
    q["solver"] = p.solver;
    q["rows"] = p.rows;
    q["spacing"] = num(p.spacing);
    q["lambda"] = num(p.lambda);
    q["particles"] = p.particles;
    q["bonds"] = p.bonds;
    if (p.solver == "explicit") {
      q["steps"] = p.steps;
      q["spectrum_s"] = num(p.spectrum_s);
      q["integration_s"] = num(p.integration_s);
    }
  } else {
    q["degree"] = p.degree;
    q["level"] = p.level;
    q["dofs"] = p.dofs;
    q["is_reference"] = p.is_reference;
  }
  nlohmann::json errs = nlohmann::json::array();
  for (const PointError& e : p.errors) errs.push_back(error_json(e));
  q["errors"] = errs;
  return q;
}

// The cheapest point of each method reaching each threshold (or why none does).
nlohmann::json cheapest_json(const SceneStudy& st) {
  nlohmann::json ch = nlohmann::json::array();
  for (const Cheapest& c : st.cheapest) {
    nlohmann::json e = {{"method", c.method}, {"metric", c.metric},
                        {"threshold", c.threshold}};
    if (c.point >= 0) {
      e["point"] = c.point;
      e["label"] = point_label(st.points[c.point]);
    } else {
      e["point"] = nullptr;
      e["none"] = c.why_none;
    }
    ch.push_back(e);
  }
  return ch;
}

}  // namespace

nlohmann::json study_json(const std::vector<SceneStudy>& studies, const StudyOptions& o) {
  nlohmann::json out;
  out["target"] = o.target;
  out["quick"] = o.quick;
  out["repetitions"] = o.repetitions;
  out["wall_time"] = "warm, in process: the median, min and max of the repetitions after a "
                     "first run (DEM: dem::run_dem, static or explicit; FEM: one level's mesh, "
                     "assembly, solve and stress post-processing)";
  out["peak_rss_mib"] = "measured: VmHWM of /proc/self/status after resetting it "
                        "(/proc/self/clear_refs) at the start of the point's repetitions; the "
                        "whole process (libraries and the heap kept from earlier points); "
                        "model_mib is MemoryModel's estimate";
  out["signed_rel_error"] = "value / reference - 1, the reference the converged FEM asked the "
                            "same question at the same place (a DEM point: its own particles, "
                            "windows and cuts)";
  nlohmann::json scenes = nlohmann::json::array();
  for (const SceneStudy& st : studies) {
    nlohmann::json j;
    j["scene"] = st.scene.name;
    j["file"] = st.scene.file;
    j["family"] = st.scene.family;
    j["members"] = st.members;
    j["metrics"] = st.metrics;
    j["reference"] = {{"label", st.reference_label}, {"degree", st.scene.fem.degree}};
    nlohmann::json ref = nlohmann::json::array();
    for (const PointError& e : st.reference) ref.push_back(error_json(e));
    j["reference"]["metrics"] = ref;
    j["fem_level_solves"] = st.fem_solves;
    nlohmann::json pts = nlohmann::json::array();
    for (const StudyPoint& p : st.points) pts.push_back(point_json(p));
    j["points"] = pts;
    nlohmann::json fits = nlohmann::json::array();
    for (const ScaleFit& f : st.fits)
      fits.push_back({{"series", f.series}, {"size", f.size}, {"exponent", num(f.exponent)},
                      {"points", f.points}});
    j["fits"] = fits;
    j["cheapest"] = cheapest_json(st);
    scenes.push_back(j);
  }
  out["scenes"] = scenes;
  return out;
}

std::string study_csv(const std::vector<SceneStudy>& studies) {
  std::ostringstream o;
  o << std::setprecision(10);
  o << "scene,method,status,packing,solver,rows,spacing,lambda,degree,level,particles,bonds,dofs,"
       "wall_median_s,wall_min_s,wall_max_s,repetitions,peak_rss_mib,model_mib,steps,metric,"
       "value,reference,reference_status,reference_error,signed_rel_error,closed_form,"
       "closed_form_rel_error\n";
  const auto v = [](double x) {
    std::ostringstream s;
    if (std::isfinite(x)) s << std::setprecision(10) << x;
    return s.str();
  };
  for (const SceneStudy& st : studies)
    for (const StudyPoint& p : st.points) {
      std::ostringstream head;
      head << st.scene.name << "," << p.method << "," << p.status << "," << p.packing << ","
           << p.solver << "," << (p.method == "dem" ? std::to_string(p.rows) : "") << ","
           << v(p.spacing) << "," << v(p.lambda) << ","
           << (p.method == "fem" ? std::to_string(p.degree) : "") << ","
           << (p.method == "fem" ? std::to_string(p.level) : "") << "," << p.particles << ","
           << p.bonds << "," << p.dofs << "," << v(p.wall.median) << "," << v(p.wall.min) << ","
           << v(p.wall.max) << "," << p.wall.repetitions << "," << v(p.peak_rss_mib) << ","
           << v(p.model_mib) << "," << p.steps << ",";
      if (p.errors.empty()) o << head.str() << ",,,,,,,\n";
      for (const PointError& e : p.errors)
        o << head.str() << e.metric << "," << v(e.value) << "," << v(e.reference) << ","
          << status_name(e.reference_verdict.status) << ","
          << v(e.reference_verdict.error_estimate) << "," << v(e.signed_rel) << ","
          << v(e.closed_form) << "," << v(e.closed_form_rel) << "\n";
    }
  return o.str();
}

std::string study_md(const std::vector<SceneStudy>& studies, const StudyOptions& o) {
  std::ostringstream md;
  md << "# Accuracy against cost: " << o.target << (o.quick ? " (quick)" : "") << "\n\n"
     << "Every point is one model of the scene: the DEM (packing, rows across the depth = "
        "height / spacing, static or explicit, lambda) or the FEM (degree, uniform level). Its "
        "error is signed, value / reference - 1, against the converged FEM asked the same "
        "question at the same place (for a DEM point at its own particles, windows and cuts), "
        "whose own error bar (from its verdict) is drawn as a band in the charts. Wall times are "
        "warm, in process, the median of " << o.repetitions << " repetitions (min and max in "
        "study.json); peak memory is the process's VmHWM reset at each point (study.json says "
        "how). Charts: `compare/report/study_chart.py` (`make study`).\n\n";
  for (const SceneStudy& st : studies) {
    md << "## " << st.scene.name << "\n\n"
       << "Scenes: " ;
    for (size_t k = 0; k < st.members.size(); ++k) md << (k ? ", " : "") << st.members[k];
    md << ". Reference: " << st.reference_label << "; " << st.fem_solves
       << " FEM level solves in this study (the timed repetitions included; the rest from the "
          "FEM cache).\n\n"
       << "| metric | reference | status | error bar | closed form |\n|---|---|---|---|---|\n";
    for (const PointError& e : st.reference)
      md << "| " << e.metric << " | " << std::setprecision(6) << e.reference << " | "
         << status_name(e.reference_verdict.status) << " | "
         << (std::isfinite(e.reference_rel) ? fixed(100 * e.reference_rel, 4) + " %" : "-")
         << " | " << (std::isfinite(e.closed_form) ? fixed(e.closed_form, 4) : "-") << " |\n";
    md << "\n" << cheapest_md(st) << "\n";
    md << "Charts: ";
    bool first = true;
    for (const char* k : {"uy_max_mm", "uy_mid_mm", "sx_mid_bottom_mpa", "m_mid_knm",
                          "v_quarter_kn", "uy_tip_mm", "uy_top_mean_mm"})
      if (std::find(st.metrics.begin(), st.metrics.end(), k) != st.metrics.end()) {
        md << (first ? "" : ", ") << "[" << k << "](" << st.scene.name << "_" << k << ".png) ("
           << "[svg](" << st.scene.name << "_" << k << ".svg))";
        first = false;
      }
    md << "; cost against size: [png](" << st.scene.name << "_cost.png) ([svg]("
       << st.scene.name << "_cost.svg)).\n\n"
       << "![" << st.scene.name << " deflection](" << st.scene.name << "_uy_max_mm.png)\n\n"
       << "![" << st.scene.name << " cost](" << st.scene.name << "_cost.png)\n\n"
       << "Cost against size, t ~ n^a (least squares in log-log, points of 1 ms or more):\n\n"
       << "| series | size | exponent a | points |\n|---|---|---|---|\n";
    for (const ScaleFit& f : st.fits)
      md << "| " << f.series << " | " << f.size << " | "
         << (std::isfinite(f.exponent) ? fixed(f.exponent, 2) : "too few points") << " | "
         << f.points << " |\n";
    md << "\nPoints:\n\n| model | status | wall median [min, max] | peak RSS / model MiB |";
    for (const std::string& k : st.metrics) md << " " << k << " |";
    md << "\n|---|---|---|---|";
    for (size_t k = 0; k < st.metrics.size(); ++k) md << "---|";
    md << "\n";
    for (const StudyPoint& p : st.points) {
      md << "| " << point_label(p) << (p.is_reference ? " (the reference)" : "") << " | "
         << p.status << (p.note.empty() ? "" : ": " + p.note) << " | " << ms(p.wall.median)
         << " [" << ms(p.wall.min) << ", " << ms(p.wall.max) << "] | "
         << (std::isfinite(p.peak_rss_mib) ? fixed(p.peak_rss_mib, 0) : "-") << " / "
         << (std::isfinite(p.model_mib) ? fixed(p.model_mib, 0) : "-") << " |";
      for (const std::string& k : st.metrics) {
        const PointError* e = error_in(p, k);
        md << " ";
        if (e && std::isfinite(e->signed_rel))
          md << std::showpos << fixed(100 * e->signed_rel, 2) << std::noshowpos << " %";
        md << " |";
      }
      md << "\n";
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace bbm::compare

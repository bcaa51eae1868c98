#include "compare/requirements.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "compare/fields.h"

namespace bbm::compare {

namespace {

bool is_extreme(const std::string& k) {
  for (const ExtremeSpec& e : extreme_specs())
    if (k == e.metric || k == eq10_name(e.metric)) return true;
  return false;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

// The singular point (clamped corner, plate end) inside the region an extreme is taken over: the
// window centred on its particle, or for an eq. (10) twin the particle's disc. Null if none.
const fem::Corner* corner_in_region(const CaseComparison& c, const std::string& k,
                                    const Location& at, const WindowedDem& wd) {
  if (at.particle < 0 || at.particle >= c.dem.model.particles.size()) return nullptr;
  const dem::Particles& p = c.dem.model.particles;
  const bool eq10 = k.find("_eq10_") != std::string::npos;
  const int w = at.particle < static_cast<int>(wd.window_of.size()) ? wd.window_of[at.particle]
                                                                     : -1;
  for (const fem::Corner& cr : c.fem.corners) {
    // A corner on the region's boundary is in it: the region is closed, and clipped to the body.
    const double tol = 1e-9 * c.scene.dem.spacing;
    bool in = false;
    if (eq10 || w < 0) {
      in = std::hypot(cr.x - p.x[at.particle], cr.y - p.y[at.particle]) <= p.r[at.particle] + tol;
    } else {
      const dem::Window& win = wd.windows[w];
      in = cr.x >= win.x0 - tol && cr.x <= win.x1 + tol && cr.y >= win.y0 - tol &&
           cr.y <= win.y1 + tol;
    }
    if (in) return &cr;
  }
  return nullptr;
}

}  // namespace

std::set<std::string> required_metrics(const Scene& s, const std::vector<std::string>& asked) {
  std::set<std::string> out;
  for (const std::string& k : asked) {
    const fem::MetricKind kind = fem::default_metric_kind(k);
    if (kind == fem::MetricKind::displacement || kind == fem::MetricKind::resultant)
      out.insert(k);
  }
  for (const std::string& k : s.compare.require) out.insert(k);
  for (const Gate& g : s.gates)
    if ((g.on == "ratio" || g.on == "fem_analytic_ratio") &&
        std::find(asked.begin(), asked.end(), g.metric) != asked.end())
      out.insert(g.metric);
  return out;
}

std::vector<Uncertified> uncertified(const CaseComparison& c) {
  std::vector<Uncertified> out;
  if (!c.has_fem) return out;
  const std::set<std::string> required = required_metrics(c.scene, c.asked);
  const WindowedDem wd = windowed_dem(c.scene, c.dem.model, nullptr);
  std::set<std::string> names(c.asked.begin(), c.asked.end());
  for (const auto& [k, r] : c.ratios) names.insert(k);
  for (const std::string& k : names) {
    // With the DEM: the metrics compared (a ratio exists: the others are round-off of this
    // scene, a moment in a column); without it (--only fem), those the study waited for.
    if (!c.fem.metrics.count(k) || (c.ran_dem ? !c.ratios.count(k) : !c.fem.gated.count(k)))
      continue;
    const auto fv = c.fem_verdicts.find(k);
    const Verdict v = fv != c.fem_verdicts.end() ? fv->second : c.fem.metrics.at(k).verdict;
    if (v.gateable() || v.status == Status::singular) continue;
    Uncertified u{k, v, required.count(k) > 0, false, ""};
    if (u.required) {
      u.why = "required (" +
              std::string(c.scene.compare.require.end() !=
                                  std::find(c.scene.compare.require.begin(),
                                            c.scene.compare.require.end(), k)
                              ? "compare.require"
                              : "a compared displacement, section resultant or gated value") +
              ")";
    } else if (is_extreme(k)) {
      const fem::Corner* cr = v.location.known() ? corner_in_region(c, k, v.location, wd) : nullptr;
      u.at_corner = cr != nullptr;
      u.why = cr ? "not required: a stress extreme whose " +
                       std::string(k.find("_eq10_") != std::string::npos ? "disc" : "window") +
                       " holds the singular point (" + num(cr->x) + ", " + num(cr->y) +
                       "), at (" + num(v.location.x) + ", " + num(v.location.y) + ")"
                 : "not required: a stress extreme the study cannot bound, at (" +
                       num(v.location.x) + ", " + num(v.location.y) + ")";
    } else {
      u.why = "not required: a stress window the study cannot bound";
    }
    out.push_back(u);
  }
  return out;
}

std::vector<std::string> required_failures(const CaseComparison& c) {
  std::vector<std::string> out;
  for (const Uncertified& u : uncertified(c))
    if (u.required)
      out.push_back(c.scene.name + ": " + u.metric + ": FEM value " +
                    status_name(u.verdict.status) + ", " + u.why + ": " + u.verdict.reason);
  for (const GateResult& g : c.gates)
    if (g.unjudged)
      out.push_back(c.scene.name + ": gate " + g.gate.metric + " (" + g.gate.on +
                    ") cannot be judged: " + g.note);
  return out;
}

nlohmann::json uncertified_json(const CaseComparison& c) {
  nlohmann::json a = nlohmann::json::array();
  for (const Uncertified& u : uncertified(c)) {
    nlohmann::json e = {{"metric", u.metric},
                        {"status", status_name(u.verdict.status)},
                        {"required", u.required},
                        {"fails_run", u.required},
                        {"why", u.why},
                        {"reason", u.verdict.reason}};
    if (u.verdict.location.known())
      e["location"] = {{"x", u.verdict.location.x}, {"y", u.verdict.location.y}};
    if (is_extreme(u.metric)) e["at_singular_corner"] = u.at_corner;
    a.push_back(e);
  }
  return a;
}

std::string uncertified_md(const CaseComparison& c) {
  const std::vector<Uncertified> list = uncertified(c);
  if (list.empty()) return "";
  std::ostringstream md;
  md << "Compared FEM values the study could not certify (the run fails only on the required "
        "ones):\n\n| metric | status | required? | reason |\n|---|---|---|---|\n";
  for (const Uncertified& u : list)
    md << "| " << u.metric << " | " << status_name(u.verdict.status) << " | "
       << (u.required ? "**" + u.why + ": fails the run**" : u.why) << " | " << u.verdict.reason
       << " |\n";
  return md.str() + "\n";
}

}  // namespace bbm::compare

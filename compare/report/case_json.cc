// results.json's object of one case (DESIGN.md, "results.json").
#include <algorithm>
#include <filesystem>

#include "compare/report/case_report.h"
#include "compare/report/report.h"
#include "compare/requirements.h"

namespace bbm::compare {

namespace fs = std::filesystem;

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

// compare_case as its phases (compare/phases.h): the DEM answers at the places both solvers
// are asked, the FEM answers the same questions on every level, the answers are paired, each
// pair judged, and the scene's gates applied to the judged values.
#include "compare/compare.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "compare/dem_vtk.h"
#include "compare/fem_warnings.h"
#include "compare/phases.h"
#include "compare/vtm.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

namespace fs = std::filesystem;

bool CaseComparison::gates_pass() const {
  for (const auto& g : gates)
    if (g.unjudged || (!g.skipped && !g.pass)) return false;
  return true;
}

namespace {

// DEM / FEM, for the quantities this scene actually carries: a ratio of two round-off values (a
// moment in a column, a deflection at a support) says nothing, so a metric whose FEM value is
// below 1e-3 of the largest of its unit is left out. The eq. (10) twins of the asked extremes
// are paired too.
std::map<std::string, double> pair(const std::vector<std::string>& asked,
                                   const std::map<std::string, double>& dem,
                                   const fem::Study& fem) {
  std::map<std::string, double> ratios, scale;
  const auto unit = unit_of;
  for (const std::string& k : asked)
    if (fem.metrics.count(k))
      scale[unit(k)] = std::max(scale[unit(k)], std::abs(fem.metrics.at(k).value));
  std::vector<std::string> ratio_names = asked;
  for (const ExtremeSpec& e : extreme_specs())
    if (std::find(asked.begin(), asked.end(), e.metric) != asked.end())
      ratio_names.push_back(eq10_name(e.metric));
  for (const std::string& k : ratio_names) {
    const auto it = fem.metrics.find(k);
    if (it == fem.metrics.end() || !dem.count(k)) continue;
    if (std::abs(it->second.value) > 1e-3 * scale[unit(k)])
      ratios[k] = dem.at(k) / it->second.value;
  }
  return ratios;
}

// The FEM's verdicts are the study's (fem_reference/convergence.cc), written back into the
// study. A resultant the scene's statics fixes (a cantilever's V and M at any cut, the
// symmetric fixed beam's V at the quarter) is exact when the FEM's value lies within its
// round-off bound of statics: the weak-form cut is discrete equilibrium. (The study alone only
// says "converged to round-off": it cannot tell that from an error hidden below the floor.)
std::map<std::string, Verdict> judge_fem(const Scene& s,
                                         const std::map<std::string, double>& analytic,
                                         fem::Study& study) {
  std::map<std::string, Verdict> out;
  for (auto& [k, fm] : study.metrics) {
    const auto a = analytic.find(k);
    const bool fixed = (s.analytic == AnalyticKind::cantilever_end_load &&
                        (k == "v_quarter_kn" || k == "m_mid_knm" || k == "m_end_knm")) ||
                       (s.analytic == AnalyticKind::fixed_beam_uniform && k == "v_quarter_kn");
    if (fixed && a != analytic.end() && fm.verdict.status == Status::converged &&
        std::abs(fm.value - a->second) <= fm.verdict.error_estimate) {
      fm.verdict.status = Status::exact;
      std::ostringstream why;
      why << std::setprecision(3) << "exact by statics: within the round-off bound "
          << fm.verdict.error_estimate << " of " << std::setprecision(10) << a->second
          << " (the weak-form cut is discrete equilibrium); " << fm.verdict.reason;
      fm.verdict.reason = why.str();
    }
    out[k] = fm.verdict;
  }
  return out;
}

// Field errors, computed on every level, so they carry the FEM study's estimate; with the
// DEM's own bar on the field error added (triangle inequality) when it has one.
void judge_fields(const std::optional<DemBars>& bars, const Places& at, const FemFields& fields,
                  CaseComparison& c) {
  const Verdict& dv = c.dem.force;
  const std::map<std::string, double> field_bars =
      bars ? field_error_bars(*bars, at.windows, fields) : std::map<std::string, double>{};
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
      if (bars) {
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
}

// The paired extremes with their places, on the finest level; each verdict learns its place.
void pair_extremes(const Places& at, const FemFields& fields, CaseComparison& c) {
  int used = 0;
  for (char u : at.windows.compared) used += u;
  c.comparison["windows_compared"] = used;
  for (const bool eq10 : {false, true}) {
    auto& out = eq10 ? c.extremes_eq10 : c.extremes;
    out = paired_extremes(at.windows, c.dem.model, fields, eq10, 1e-6);
    for (const PairedExtreme& e : out) {
      if (c.dem_verdicts.count(e.metric)) c.dem_verdicts[e.metric].location = e.dem_at;
      if (c.fem_verdicts.count(e.metric)) c.fem_verdicts[e.metric].location = e.fem_at;
      if (c.ratio_verdicts.count(e.metric)) c.ratio_verdicts[e.metric].location = e.dem_at;
    }
  }
}

// The DEM's files (compare/dem_vtk.h), into the case's file lists: after the DEM's own frames,
// where the DEM run used to put its final .vtp. Returns their paths (.vtp, supports), or none.
std::vector<std::string> dem_files(const Scene& s, const CompareOptions& o, const Places& at,
                                   const DemVtkInput& in, CaseComparison& c) {
  if (!o.run_dem || !at.dem_answered) return {};
  const std::vector<std::string> f = write_dem_vtk(in, o.out_dir, dem_stem(s, o.dem));
  c.dem.files.insert(c.dem.files.end(), f.begin(), f.end());
  c.files.insert(c.files.begin() + static_cast<long>(c.dem.files.size() - f.size()), f.begin(),
                 f.end());
  return f;
}

// Whether this comparison writes the ParaView bundle: the gated lambda's, with the FEM's files.
bool bundles(const Scene& s, double lambda, const CompareOptions& o, const CaseComparison& c) {
  return !o.out_dir.empty() && fem::stack::rank() == 0 && !c.fem.files.empty() &&
         lambda == s.dem.lambda();
}

// The ParaView bundle of the gated lambda: the DEM's final state and its supports, moved up
// kDemOffsetHeights body heights (their FieldData says so), and the FEM field in its own
// coordinates (under MPI every rank's piece, listed in one multi-piece block: ParaView cannot
// read a .pvtu inside a .vtm). Returns the .vtm's path.
std::string write_bundle(const Scene& s, const std::vector<std::string>& dem,
                         const CompareOptions& o, const CaseComparison& c) {
  std::vector<VtmBlock> blocks;
  if (dem.size() == 2) {
    blocks.push_back({"dem", {fs::path(dem[0]).filename().string()}});
    blocks.push_back({"supports", {fs::path(dem[1]).filename().string()}});
  }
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
  return vtm;
}

// The FEM half: its answers, the pairs, their verdicts, the field errors and extremes, the
// bundle.
void compare_fem(const Scene& s, double lambda, const CompareOptions& o, const Places& at,
                 const std::optional<DemBars>& bars, CaseComparison& c) {
  c.has_fem = true;
  FemAnswers fa = answer_fem(s, o, c.dem.model, at, c.asked);
  c.fem = std::move(fa.study);
  c.warnings.insert(c.warnings.end(), fa.warnings.begin(), fa.warnings.end());
  if (fa.chosen_degree > 0) {
    c.fem_degree_choice = fa.degree_choice;
    c.scene.fem.degree = fa.chosen_degree;
  }
  if (!o.fem_study) c.files.insert(c.files.end(), c.fem.files.begin(), c.fem.files.end());
  c.ratios = pair(c.asked, c.dem_metrics, c.fem);
  // A ratio carries the weaker of its two sides' verdicts (verdict.h).
  c.fem_verdicts = judge_fem(s, c.analytic, c.fem);
  for (const auto& [k, v] : c.ratios)
    c.ratio_verdicts[k] = ratio_verdict(c.dem_metrics.at(k), c.dem_verdicts.at(k),
                                        c.fem.metrics.at(k).value, c.fem_verdicts.at(k));
  judge_fields(bars, at, fa.fields, c);
  if (at.dem_answered) pair_extremes(at, fa.fields, c);
  // The FEM's values beside the DEM's in its file; not under MPI, where a rank's sampler holds
  // its own piece of the mesh only.
  const bool serial = fem::stack::size() == 1;
  const bool bundle = bundles(s, lambda, o, c);
  const DemVtkInput in{s, c.dem, at.windows, serial ? &fa.fields : nullptr,
                       serial ? &c.fem.finest.sampler : nullptr, bundle};
  const std::vector<std::string> dem = dem_files(s, o, at, in, c);
  if (bundle) c.files.push_back(write_bundle(s, dem, o, c));
}

}  // namespace

CaseComparison compare_case(const Scene& s, double lambda, const CompareOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseComparison c;
  c.scene = s;
  c.lambda = lambda;
  c.asked = scene_metrics(s);
  c.ran_dem = o.run_dem;
  c.dem = run_dem_side(s, lambda, o);
  c.files = c.dem.files;
  c.warnings = s.warnings;  // keys nothing uses (cases/scene_validate.cc)
  c.warnings.insert(c.warnings.end(), c.dem.warnings.begin(), c.dem.warnings.end());
  if (o.run_fem)  // Q1 in bending, volumetric locking (compare/fem_warnings.cc)
    for (const std::string& w : failure::fem_warnings(s)) c.warnings.push_back(w);
  const Places at = places(s, c.dem, o.run_dem);
  DemAnswers da = answer_dem(s, c.dem, at);
  c.dem_metrics = std::move(da.metrics);
  c.dem_verdicts = std::move(da.verdicts);
  c.analytic = closed_forms(s, at.probes);
  if (o.run_fem && s.compare.run_fem)
    compare_fem(s, lambda, o, at, da.bars, c);
  else
    dem_files(s, o, at, DemVtkInput{s, c.dem, at.windows}, c);
  for (const Gate& g : s.gates) c.gates.push_back(judge_gate(s, g, c, o));
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace bbm::compare

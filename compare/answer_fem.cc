// The FEM's side of a comparison: the same questions asked of every level of its convergence
// study (fem_reference/study.cc), from the level cache where it can, the degree chosen for
// fem.degree = "auto", and a lambda series' reuse of one study.
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <memory>
#include <set>
#include <sstream>

#include "compare/phases.h"
#include "compare/requirements.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

namespace fs = std::filesystem;

namespace {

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

// The solve options and the stop rule the scene asks for.
fem::SolveOptions solve_options(const Scene& s, const CompareOptions& o,
                                const std::vector<std::string>& asked) {
  fem::SolveOptions fo;
  fo.degree = s.fem.degree;
  fo.plane_strain = s.fem.plane_strain;
  fo.adaptive = s.fem.adaptive;
  fo.direct_solver = s.fem.solver;
  // Past fem.refinements' default depth the study refines for the required metrics only.
  fo.required = required_metrics(s, asked);
  if (!o.out_dir.empty()) fo.vtu_path = (fs::path(o.out_dir) / ("fem_" + s.name + ".vtu")).string();
  return fo;
}

// A lambda series: the FEM does not depend on lambda, solved once. But the questions that
// compare with this lambda's DEM do: asked again, of the finest level only, so they carry no
// error estimate (undetermined, never gated).
void reask_of_finest(const dem::Model& m, const Places& at, FemAnswers& a) {
  std::map<std::string, double> q;
  windowed_fem_metrics(at.windows, m, a.study.finest.sampler, at.fibres, q, a.fields);
  for (auto& [k, fm] : a.study.metrics)
    if ((k.rfind("cmp_", 0) == 0 || k.rfind("fem_at_dem_", 0) == 0) && q.count(k)) {
      fm = fem::ConvergedMetric{};
      fm.value = q.at(k);
      fm.verdict = Verdict::with_reason(
          Status::undetermined, "asked again of the finest level only (a lambda series "
                                "reuses the FEM study): no convergence evidence");
    }
}

}  // namespace

FemAnswers answer_fem(const Scene& s, const CompareOptions& o, const dem::Model& m,
                      const Places& at, const std::vector<std::string>& asked) {
  FemAnswers a;
  // The same questions, asked of every FEM level: displacements at the particles' centres,
  // the stresses averaged over the same windows (and, for eq. (10), the same discs),
  // resultants across the same cuts. Each answer says what kind of quantity it is, so the
  // convergence analysis judges it by its own rules (fem_reference/convergence.cc): window and
  // disc averages are integrable (never singular), the field_* extremes over the body are not.
  auto questions = [&](const fem::Sampler& smp) { return ask_fem(s, m, at, smp, a.fields); };
  fem::SolveOptions fo = solve_options(s, o, asked);
  // Default: wait for every compared metric (window and disc averages, resultants); a
  // singular one settles the study too (fem_reference/study.cc), so none is compared at a
  // level whose own change says it has not converged.
  const std::vector<std::string>& on = s.fem.converge_on.empty() ? asked : s.fem.converge_on;
  const std::set<std::string> stop(on.begin(), on.end());
  if (o.fem_study) {
    a.study = *o.fem_study;
    reask_of_finest(m, at, a);
    return a;
  }
  const auto study = [&](const fem::SolveOptions& so) {
    std::unique_ptr<fem::LevelCache> cache;
    if (!o.fem_cache_dir.empty() && fem::stack::size() == 1)
      cache = std::make_unique<fem::LevelCache>(o.fem_cache_dir, fem::continuum_key(s, so));
    fem::Study st = fem::stack::converge(s, so, questions, stop, s.fem.first_level, cache.get());
    a.warnings.insert(a.warnings.end(), st.warnings.begin(), st.warnings.end());
    return st;
  };
  if (s.fem.degree_auto) {
    fo.degree = choose_degree(s, fo, study, a.degree_choice);
    a.chosen_degree = fo.degree;
  }
  a.study = study(fo);
  return a;
}

}  // namespace bbm::compare

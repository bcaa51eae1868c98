// The convergence study: solve level after level until the metrics that decide it are exact,
// converged within the scene's tolerance or singular (convergence.cc); no deal.II here. Up to
// fem.refinements it waits for all of them; past it (when the scene leaves fem.refinements at
// its default) for the required ones only (SolveOptions::required), since a stress at a
// clamped corner may never settle under uniform refinement and must not spend the budget that
// a deflection needs; the DOF budget (fem.max_dofs, max_memory_mib) stops it in any case.
// It lives in bbm_fem_field, not libbbm_fem.so, and gets its solver from a factory (study.h),
// so that a study whose levels all come from the cache loads no deal.II.
#include "fem_reference/study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

namespace bbm::fem {

namespace {

std::string unit_of(const std::string& k) {
  const size_t p = k.rfind('_');
  return p == std::string::npos ? k : k.substr(p);
}

bool settled(const ConvergedMetric& m) {
  const Status s = m.verdict.status;
  return s == Status::exact || s == Status::converged || s == Status::singular;
}

// At or past fem.refinements: a level given in the scene is the last; the default one is where
// the study stops waiting for every metric, and it goes on for the required ones (those it has:
// a name it does not compute is not waited for) until they settle or FemSettings::kMaxLevel.
bool past_depth_done(const Scene& s, const SolveOptions& o, const Study& st, size_t levels,
                     int level) {
  if (s.fem.refinements_given || o.adaptive || level >= FemSettings::kMaxLevel) return true;
  if (levels < 3) return false;
  for (const std::string& k : o.required) {
    const auto it = st.metrics.find(k);
    if (it != st.metrics.end() && !settled(it->second)) return false;
  }
  return true;
}

// What converge() was asked (the cache dropped for an adaptive study).
struct StudyPlan {
  const Scene& s;
  const SolveOptions& o;
  const MetricFn& metrics;
  const std::set<std::string>& stop_on;
  int first_level;
  const LevelCache* cache;
};

// The solver is built only when a level is not in the cache, and refined up to it: `make` is
// what loads libbbm_fem.so in the CLI (fem_reference/stack.cc).
struct LazySolver {
  const SolverFactory& make;
  const Scene& s;
  SolveOptions quiet;  // only the finest level is written, once, at the end
  std::unique_ptr<LevelSolver> solver;
  LevelSolver& at(int level) {
    if (!solver) solver = make(s, quiet);
    while (solver->level() < level) solver->refine();
    return *solver;
  }
};

// The series the verdicts are read from: per level, and per metric and level.
struct Series {
  std::vector<int> levels;
  std::vector<long> dofs;
  std::vector<double> h, noise;
  std::map<std::string, std::vector<double>> values, local_h;
  std::map<std::string, std::vector<Location>> where;
  std::map<std::string, MetricKind> kinds;
};

// The level from the cache or solved; none when its solve failed after a level that did not
// (the study then ends there, st says why).
std::optional<LevelSolution> next_level(const StudyPlan& p, int level, LazySolver& solver,
                                        const Series& ser, Study& st) {
  LevelSolution ls;
  std::optional<LevelSolution> hit;
  if (p.cache) hit = p.cache->load(level, p.s.geometry.thickness);
  if (hit) {
    ls = std::move(*hit);
    ++st.cached_levels;
  } else {
    try {
      // Adaptive refinement numbers its steps from the solver's own count.
      ls = solver.at(p.o.adaptive ? solver.solver ? solver.solver->level() : p.first_level
                                  : level).solve();
    } catch (const SolverError& e) {
      if (ser.levels.empty()) throw;  // nothing to fall back on
      st.stop_reason = "solver";
      st.failure = "the solve of level " + std::to_string(level) + " failed (" + e.what() +
                   "); the results are those of level " + std::to_string(ser.levels.back());
      return std::nullopt;
    }
    if (p.cache) p.cache->save(ls);
  }
  return ls;
}

// The level's summary and its place in the series: DOFs, mesh size, round-off.
void record_level(const StudyPlan& p, const LevelSolution& ls, Series& ser, Study& st) {
  // Convergence is read from the changes between levels; a level on the same mesh as the one
  // before changes nothing and would read as converged to round-off. Refinement always adds
  // cells (plane_elasticity.cc, refine), so this is a broken invariant, said as a failure.
  if (!ser.dofs.empty() && ls.dofs <= ser.dofs.back())
    throw SolverError("level " + std::to_string(ls.level) + " has " +
                      std::to_string(ls.dofs) + " DOFs, no more than level " +
                      std::to_string(ser.levels.back()) +
                      ": the mesh was not refined, so no convergence can be read from it");
  st.levels.push_back({ls.level, ls.dofs, ls.cells, ls.wall_s, ls.kelly_estimate,
                       ls.iterations, ls.solver, ls.backward_error, ls.refinement_change,
                       ls.condition_estimate});
  ser.levels.push_back(ls.level);
  ser.dofs.push_back(ls.dofs);
  // The base mesh has one about-square cell across the shorter side.
  const double h0 = std::min(p.s.geometry.width, p.s.geometry.height);
  // Mesh size: h0 / 2^level for uniform refinement; an adaptive mesh's effective size goes
  // as N^(-1/2).
  ser.h.push_back(!p.o.adaptive ? h0 * std::pow(0.5, ls.level)
                                : h0 * std::pow(0.5, p.first_level) *
                                      std::sqrt(static_cast<double>(ser.dofs.front()) / ls.dofs));
  ser.noise.push_back(ls.condition_estimate * std::numeric_limits<double>::epsilon());
}

// The level's answers, added to each metric's series.
void ask_metrics(const StudyPlan& p, const LevelSolution& ls, Series& ser) {
  const LevelAnswers a = p.metrics(ls.sampler);
  for (const auto& [k, v] : a.values) {
    ser.values[k].push_back(v);
    const auto w = a.where.find(k);
    ser.where[k].push_back(w == a.where.end() ? Location{} : w->second);
    const auto kk = a.kind.find(k);
    ser.kinds[k] = kk == a.kind.end() ? default_metric_kind(k) : kk->second;
    // An extreme grows with the cells around it: its order is measured in the local size.
    const double hl = ser.kinds[k] == MetricKind::stress_extreme && ser.where[k].back().known()
                          ? ls.sampler.cell_size_at(ser.where[k].back().x, ser.where[k].back().y)
                          : NAN;
    ser.local_h[k].push_back(std::isfinite(hl) ? hl : ser.h.back());
  }
  for (const std::string& k : p.stop_on)
    if (!ser.values.count(k))
      throw InputError(p.s.file, "fem.converge_on", "unknown metric \"" + k + "\"");
}

// Every metric's verdict over the levels so far (convergence.cc).
void judge_metrics(const StudyPlan& p, Series& ser, Study& st) {
  // The scale of each unit (the largest value of it that is not a field extreme, which may
  // grow without bound): round-off and the tolerance floor are relative to it.
  std::map<std::string, double> scale;
  for (const auto& [k, v] : ser.values)
    if (ser.kinds[k] != MetricKind::stress_extreme)
      scale[unit_of(k)] = std::max(scale[unit_of(k)], std::abs(v.back()));
  st.metrics.clear();
  for (const auto& [k, v] : ser.values) {
    ConvergenceInput in;
    in.levels = ser.levels;
    in.dofs = ser.dofs;
    in.values = v;
    in.h = ser.local_h[k];
    in.where = ser.where[k];
    in.noise = ser.noise;
    in.kind = ser.kinds[k];
    in.degree = p.o.degree;
    in.tolerance = p.s.fem.tolerance;
    in.scale = scale.count(unit_of(k)) ? scale[unit_of(k)] : 0.0;
    in.corners = st.corners;
    st.metrics[k] = analyse_convergence(in);
  }
}

// Whether the study stops after this level, and why (st.stop_reason).
bool stop_after(const StudyPlan& p, int level, const Series& ser, Study& st) {
  bool done = ser.levels.size() >= 3;
  for (const std::string& k : p.stop_on) done = done && settled(st.metrics.at(k));
  if (done) {
    st.reached_tolerance = true;
    st.stop_reason = "tolerance";
    return true;
  }
  if (level >= p.s.fem.refinements && past_depth_done(p.s, p.o, st, ser.levels.size(), level)) {
    st.stop_reason = level > p.s.fem.refinements ? "required" : "refinements";
    return true;
  }
  // The next uniform level has about four times the DOFs; stop before the budget.
  if (4.0 * static_cast<double>(ser.dofs.back()) > static_cast<double>(p.s.fem.dof_budget())) {
    st.budget_reached = true;
    st.stop_reason = "budget";
    return true;
  }
  return false;
}

// The finest level's field to o.vtu_path: copied from the cache, or written by a solver.
void write_finest_field(const StudyPlan& p, LazySolver& solver, Study& st) {
  const SolveOptions& o = p.o;
  const LevelCache* cache = p.cache;
  // After a failed adaptive level the solver holds the failed mesh: no field is written.
  if (!o.vtu_path.empty() && !(o.adaptive && st.stop_reason == "solver")) {
    const int finest = st.finest.level;
    if (cache && cache->copy_vtu(finest, o.vtu_path)) {
      st.files = {o.vtu_path};
    } else {
      // The field of the finest level, written by a solver that holds it (solved again when the
      // level came from the cache without its .vtu).
      if (o.adaptive || !solver.solver || solver.solver->level() != finest) {
        if (!o.adaptive) {
          solver.solver.reset();
          solver.at(finest).solve();
        }
      }
      st.files = solver.solver->write_vtu(o.vtu_path);
      if (cache && st.files.size() == 1) cache->save_vtu(finest, st.files.front());
    }
  }
}

// What every value that did not settle owes to the stop.
void explain_stop(const StudyPlan& p, const Series& ser, Study& st) {
  const Scene& s = p.s;
  std::string why;
  const std::string last = std::to_string(ser.levels.back());
  if (st.stop_reason == "refinements" && s.fem.refinements_given)
    why = "the study stopped at level " + last + " (fem.refinements = " +
          std::to_string(s.fem.refinements) + ")";
  else if (st.stop_reason == "refinements" || st.stop_reason == "required")
    why = "the study stopped at level " + last + ": it waits for every metric up to level " +
          std::to_string(s.fem.refinements) + " (fem.refinements' default) and past it for " +
          "the required ones only, which " +
          (ser.levels.back() >= FemSettings::kMaxLevel
               ? "reached the last level " + std::to_string(FemSettings::kMaxLevel)
               : std::string("are certified"));
  else if (st.stop_reason == "budget")
    why = "the study stopped at level " + last +
          ": the next level would exceed the budget (fem.max_dofs or max_memory_mib)";
  else if (st.stop_reason == "solver")
    why = st.failure;
  for (auto& [k, m] : st.metrics)
    if (!settled(m) && !why.empty()) m.verdict.reason += "; " + why;
}

}  // namespace

Study converge_with(const SolverFactory& make, const Scene& s, const SolveOptions& o,
                    const MetricFn& metrics, const std::set<std::string>& stop_on,
                    int first_level, const LevelCache* cache) {
  const auto t0 = std::chrono::steady_clock::now();
  Study st;
  st.gated = stop_on;
  st.corners = singular_corners(s, o.plane_strain);
  LazySolver solver{make, s, o, nullptr};
  solver.quiet.vtu_path.clear();
  if (o.adaptive) cache = nullptr;  // an adaptive mesh depends on the solutions before it
  const StudyPlan p{s, o, metrics, stop_on, first_level, cache};
  Series ser;
  for (int level = first_level;; ++level) {
    std::optional<LevelSolution> ls = next_level(p, level, solver, ser, st);
    if (!ls) break;
    record_level(p, *ls, ser, st);
    ask_metrics(p, *ls, ser);
    judge_metrics(p, ser, st);
    st.finest = std::move(*ls);
    if (stop_after(p, level, ser, st)) break;
    if (o.adaptive) solver.at(0).refine();
  }
  write_finest_field(p, solver, st);
  if (cache) st.warnings = cache->problems();
  explain_stop(p, ser, st);
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace bbm::fem

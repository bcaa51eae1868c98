// The convergence study: solve level after level until the metrics that decide it are exact,
// converged within the scene's tolerance or singular (convergence.cc); no deal.II here. Up to
// fem.refinements it waits for all of them; past it (when the scene leaves fem.refinements at
// its default) for the required ones only (SolveOptions::required), since a stress at a
// clamped corner may never settle under uniform refinement and must not spend the budget that
// a deflection needs; the DOF budget (fem.max_dofs, max_memory_mib) stops it in any case.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "fem_reference/fem.h"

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

}  // namespace

Study converge(const Scene& s, const SolveOptions& o, const MetricFn& metrics,
               const std::set<std::string>& stop_on, int first_level, const LevelCache* cache) {
  const auto t0 = std::chrono::steady_clock::now();
  Study st;
  st.gated = stop_on;
  st.corners = singular_corners(s, o.plane_strain);
  SolveOptions quiet = o;
  quiet.vtu_path.clear();  // only the finest level is written, once, at the end
  if (o.adaptive) cache = nullptr;  // an adaptive mesh depends on the solutions before it
  // The solver is built only when a level is not in the cache, and refined up to it.
  std::unique_ptr<Solver> solver;
  const auto solver_at = [&](int level) -> Solver& {
    if (!solver) solver = std::make_unique<Solver>(s, quiet);
    while (solver->level() < level) solver->refine();
    return *solver;
  };
  // The base mesh has one about-square cell across the shorter side.
  const double h0 = std::min(s.geometry.width, s.geometry.height);
  std::vector<int> levels;
  std::vector<long> dofs;
  std::vector<double> h, noise;
  std::map<std::string, std::vector<double>> values, local_h;
  std::map<std::string, std::vector<Location>> where;
  std::map<std::string, MetricKind> kinds;
  for (int level = first_level;; ++level) {
    LevelSolution ls;
    std::optional<LevelSolution> hit;
    if (cache) hit = cache->load(level, s.geometry.thickness);
    if (hit) {
      ls = std::move(*hit);
      ++st.cached_levels;
    } else {
      try {
        // Adaptive refinement numbers its steps from the solver's own count.
        ls = solver_at(o.adaptive ? solver ? solver->level() : first_level : level).solve();
      } catch (const SolverError& e) {
        if (levels.empty()) throw;  // nothing to fall back on
        st.stop_reason = "solver";
        st.failure = "the solve of level " + std::to_string(level) + " failed (" + e.what() +
                     "); the results are those of level " + std::to_string(levels.back());
        break;
      }
      if (cache) cache->save(ls);
    }
    // Convergence is read from the changes between levels; a level on the same mesh as the one
    // before changes nothing and would read as converged to round-off. Refinement always adds
    // cells (plane_elasticity.cc, refine), so this is a broken invariant, said as a failure.
    if (!dofs.empty() && ls.dofs <= dofs.back())
      throw SolverError("level " + std::to_string(ls.level) + " has " +
                        std::to_string(ls.dofs) + " DOFs, no more than level " +
                        std::to_string(levels.back()) +
                        ": the mesh was not refined, so no convergence can be read from it");
    st.levels.push_back({ls.level, ls.dofs, ls.cells, ls.wall_s, ls.kelly_estimate,
                         ls.iterations, ls.solver, ls.backward_error, ls.refinement_change,
                         ls.condition_estimate});
    levels.push_back(ls.level);
    dofs.push_back(ls.dofs);
    // Mesh size: h0 / 2^level for uniform refinement; an adaptive mesh's effective size goes
    // as N^(-1/2).
    h.push_back(!o.adaptive ? h0 * std::pow(0.5, ls.level)
                            : h0 * std::pow(0.5, first_level) *
                                  std::sqrt(static_cast<double>(dofs.front()) / ls.dofs));
    noise.push_back(ls.condition_estimate * std::numeric_limits<double>::epsilon());
    const LevelAnswers a = metrics(ls.sampler);
    for (const auto& [k, v] : a.values) {
      values[k].push_back(v);
      const auto w = a.where.find(k);
      where[k].push_back(w == a.where.end() ? Location{} : w->second);
      const auto kk = a.kind.find(k);
      kinds[k] = kk == a.kind.end() ? default_metric_kind(k) : kk->second;
      // An extreme grows with the cells around it: its order is measured in the local size.
      const double hl = kinds[k] == MetricKind::stress_extreme && where[k].back().known()
                            ? ls.sampler.cell_size_at(where[k].back().x, where[k].back().y)
                            : NAN;
      local_h[k].push_back(std::isfinite(hl) ? hl : h.back());
    }
    for (const std::string& k : stop_on)
      if (!values.count(k))
        throw InputError(s.file, "fem.converge_on", "unknown metric \"" + k + "\"");
    // The scale of each unit (the largest value of it that is not a field extreme, which may
    // grow without bound): round-off and the tolerance floor are relative to it.
    std::map<std::string, double> scale;
    for (const auto& [k, v] : values)
      if (kinds[k] != MetricKind::stress_extreme)
        scale[unit_of(k)] = std::max(scale[unit_of(k)], std::abs(v.back()));
    st.metrics.clear();
    for (const auto& [k, v] : values) {
      ConvergenceInput in;
      in.levels = levels;
      in.dofs = dofs;
      in.values = v;
      in.h = local_h[k];
      in.where = where[k];
      in.noise = noise;
      in.kind = kinds[k];
      in.degree = o.degree;
      in.tolerance = s.fem.tolerance;
      in.scale = scale.count(unit_of(k)) ? scale[unit_of(k)] : 0.0;
      in.corners = st.corners;
      st.metrics[k] = analyse_convergence(in);
    }
    st.finest = std::move(ls);
    bool done = levels.size() >= 3;
    for (const std::string& k : stop_on) done = done && settled(st.metrics.at(k));
    if (done) {
      st.reached_tolerance = true;
      st.stop_reason = "tolerance";
      break;
    }
    if (level >= s.fem.refinements && past_depth_done(s, o, st, levels.size(), level)) {
      st.stop_reason = level > s.fem.refinements ? "required" : "refinements";
      break;
    }
    // The next uniform level has about four times the DOFs; stop before the budget.
    if (4.0 * static_cast<double>(dofs.back()) > static_cast<double>(s.fem.dof_budget())) {
      st.budget_reached = true;
      st.stop_reason = "budget";
      break;
    }
    if (o.adaptive) solver_at(0).refine();
  }
  // After a failed adaptive level the solver holds the failed mesh: no field is written.
  if (!o.vtu_path.empty() && !(o.adaptive && st.stop_reason == "solver")) {
    const int finest = st.finest.level;
    if (cache && cache->copy_vtu(finest, o.vtu_path)) {
      st.files = {o.vtu_path};
    } else {
      // The field of the finest level, written by a solver that holds it (solved again when the
      // level came from the cache without its .vtu).
      if (o.adaptive || !solver || solver->level() != finest) {
        if (!o.adaptive) {
          solver.reset();
          solver_at(finest).solve();
        }
      }
      st.files = solver->write_vtu(o.vtu_path);
      if (cache && st.files.size() == 1) cache->save_vtu(finest, st.files.front());
    }
  }
  if (cache) st.warnings = cache->problems();
  // What every value that did not settle owes to the stop.
  std::string why;
  const std::string last = std::to_string(levels.back());
  if (st.stop_reason == "refinements" && s.fem.refinements_given)
    why = "the study stopped at level " + last + " (fem.refinements = " +
          std::to_string(s.fem.refinements) + ")";
  else if (st.stop_reason == "refinements" || st.stop_reason == "required")
    why = "the study stopped at level " + last + ": it waits for every metric up to level " +
          std::to_string(s.fem.refinements) + " (fem.refinements' default) and past it for " +
          "the required ones only, which " +
          (levels.back() >= FemSettings::kMaxLevel ? "reached the last level " +
                                                         std::to_string(FemSettings::kMaxLevel)
                                                   : std::string("are certified"));
  else if (st.stop_reason == "budget")
    why = "the study stopped at level " + last +
          ": the next level would exceed the budget (fem.max_dofs or max_memory_mib)";
  else if (st.stop_reason == "solver")
    why = st.failure;
  for (auto& [k, m] : st.metrics)
    if (!settled(m) && !why.empty()) m.verdict.reason += "; " + why;
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace bbm::fem

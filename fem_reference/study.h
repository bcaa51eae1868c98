// The convergence study (study.cc) and the solver it drives, kept apart: the study is plain
// C++ in bbm_fem_field, and it asks for a solver only when a level is not in the level cache.
// So a serial run whose every level is cached never loads libbbm_fem.so (deal.II and ~200
// libraries: 0.3-0.6 CPU-seconds of dynamic linking, bench/freefem/README.md "Start-up");
// fem_reference/stack.cc hands the study a factory that loads the library on its first call.
#pragma once

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "fem_reference/fem.h"

namespace bbm::fem {

// What the study asks of a solver (fem.h's Solver, behind this in libbbm_fem.so).
class LevelSolver {
 public:
  virtual ~LevelSolver() = default;
  virtual int level() const = 0;
  virtual void refine() = 0;
  virtual LevelSolution solve() = 0;
  virtual std::vector<std::string> write_vtu(const std::string& path) = 0;
};
using SolverFactory =
    std::function<std::unique_ptr<LevelSolver>(const Scene&, const SolveOptions&)>;

// fem.h's Solver as a LevelSolver (level_solver.cc, in libbbm_fem.so only).
std::unique_ptr<LevelSolver> make_level_solver(const Scene& s, const SolveOptions& o);

// fem::converge with the solver made by `make`, called at most when a level must be solved
// or a field written that the cache does not hold (fem::converge passes make_level_solver).
Study converge_with(const SolverFactory& make, const Scene& s, const SolveOptions& o,
                    const MetricFn& metrics, const std::set<std::string>& stop_on,
                    int first_level = 0, const LevelCache* cache = nullptr);

}  // namespace bbm::fem

// The deal.II solver behind the study's seam (study.h): fem::converge and make_level_solver,
// the entries libbbm_fem.so gives the study. No deal.II here (Solver's pimpl hides it).
#include "fem_reference/study.h"

namespace bbm::fem {

namespace {

class DealiiLevelSolver final : public LevelSolver {
 public:
  DealiiLevelSolver(const Scene& s, const SolveOptions& o) : solver_(s, o) {}
  int level() const override { return solver_.level(); }
  void refine() override { solver_.refine(); }
  LevelSolution solve() override { return solver_.solve(); }
  std::vector<std::string> write_vtu(const std::string& path) override {
    return solver_.write_vtu(path);
  }

 private:
  Solver solver_;
};

}  // namespace

std::unique_ptr<LevelSolver> make_level_solver(const Scene& s, const SolveOptions& o) {
  return std::make_unique<DealiiLevelSolver>(s, o);
}

Study converge(const Scene& s, const SolveOptions& o, const MetricFn& metrics,
               const std::set<std::string>& stop_on, int first_level, const LevelCache* cache) {
  return converge_with(&make_level_solver, s, o, metrics, stop_on, first_level, cache);
}

}  // namespace bbm::fem

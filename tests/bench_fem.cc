// FEM benchmarks (Google Benchmark, Release). Target (issue 4): the fixed beam to 1e-4 relative
// estimated error in the midspan deflection in at most 1 s on one core, assembly + solve +
// post-processing of every level included. Counters: levels, finest DOFs, and per-level
// DOFs / milliseconds from the last run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "fem_reference/fem.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::fem;

namespace {

Scene fixed_beam() {
  Scene s = test::fixed_beam_scene();
  s.fem.degree = 2;
  s.fem.refinements = 7;
  s.fem.refinements_given = true;
  s.fem.tolerance = 1e-4;
  return s;
}

void BM_FemFixedBeamTo1e4(benchmark::State& st) {
  Scene s = fixed_beam();
  s.fem.degree = static_cast<int>(st.range(0));
  SolveOptions o;
  o.degree = s.fem.degree;
  Study last;
  for (auto _ : st) {
    last = converge(
        s, o,
        [&](const Sampler& smp) {
          return std::map<std::string, double>{
              {"uy_mid_mm", smp.displacement(3.0, 0.5)[1] * 1e3}};
        },
        {"uy_mid_mm"}, 0);
  }
  const auto& m = last.metrics.at("uy_mid_mm");
  st.counters["levels"] = static_cast<double>(last.levels.size());
  st.counters["dofs"] = static_cast<double>(last.finest.dofs);
  st.counters["rel_error_est"] = m.verdict.error_estimate / std::abs(m.value);
  for (const auto& l : last.levels)
    st.counters["ms_L" + std::to_string(l.level) + "_" + std::to_string(l.dofs)] =
        l.wall_s * 1e3;
}
BENCHMARK(BM_FemFixedBeamTo1e4)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

// The static solve's growth with size (issue 13: "no worse than N^1.15 up to 10^6 particles"),
// measured so that the machine's drift cancels.
//
// Why a benchmark of its own: on the project VM the same solve's time drifts by up to 1.5x
// between minutes (host memory and CPU contention: user time, not only page faults, moves).
// Timing each size in its own benchmark, one after the other, puts that drift into the fitted
// exponent: five such passes gave N^1.07 to N^1.20 for the same code (README, "Performance").
// Here one process holds the four models (19k, 77k, 308k and 1M particles) and runs rounds;
// each round times every size once, in turn, forwards on odd rounds and backwards on even ones
// (so a linear drift within two rounds affects small and large sizes alike), and the small
// sizes as the median of several solves over about a second (so one short hiccup does not
// decide them). Each round gives a least-squares exponent over the four sizes and one from the
// two ends; the counters are their median, minimum and maximum over the rounds: a paired
// measurement, as an A/B is. The benchmarks' allocator keeps freed memory (tests/bench_main.cc),
// so the rounds run on warm pages at every size; the first solve of each size (first*_s,
// first_exp_fit) is the rough cold figure.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "compare/studies/scaling.h"
#include "dem/model.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;
using bbm::compare::loglog_slope;
using bbm::compare::median;

namespace {

double seconds_of_solve(const Model& m) {
  const auto t0 = std::chrono::steady_clock::now();
  benchmark::DoNotOptimize(solve_static(m).data());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Arg 0: the static solver (0 direct, 1 amg, 2 auto, the default); arg 1: rounds.
void BM_StaticGrowthInterleaved(benchmark::State& st) {
  const DemStaticSolver solver[] = {DemStaticSolver::direct, DemStaticSolver::amg,
                                    DemStaticSolver::automatic};
  const int rows[] = {40, 80, 160, 289};  // cells across the depth: 19k, 77k, 308k, 1M particles
  std::vector<Model> models;
  std::vector<double> sizes;
  for (int n : rows) {
    Scene scene = test::fixed_beam_scene(1.0 / n);
    scene.dem.static_solver = solver[st.range(0)];  // build_model resolves "auto" by size
    models.push_back(build_model(scene, 0.715));
    sizes.push_back(static_cast<double>(models.back().particles.size()));
  }
  const int rounds = static_cast<int>(st.range(1));
  std::vector<std::vector<double>> times(models.size());
  std::vector<double> fits, ends;
  std::vector<double> first(models.size());
  for (auto _ : st) {
    // First solves, smallest first, after a tiny one has loaded the AMG's library and started
    // MPI: each size needs more memory than all freed before it, so these touch mostly fresh
    // pages, as a single run does (one sample each: a rough figure, the rounds below are the
    // measurement).
    Model tiny = build_model(test::fixed_beam_scene(1.0 / 4), 0.715);
    tiny.static_solver = models.back().static_solver;
    seconds_of_solve(tiny);
    for (size_t s = 0; s < models.size(); ++s) first[s] = seconds_of_solve(models[s]);
    for (int r = 0; r < rounds; ++r) {
      std::vector<double> t(models.size());
      for (size_t k = 0; k < models.size(); ++k) {
        const size_t s = r % 2 == 0 ? k : models.size() - 1 - k;
        std::vector<double> one{seconds_of_solve(models[s])};
        while (one.size() < 15 && one.size() * one.front() < 1.0)
          one.push_back(seconds_of_solve(models[s]));
        t[s] = median(one);
        times[s].push_back(t[s]);
      }
      std::vector<std::pair<double, double>> pts;
      for (size_t s = 0; s < sizes.size(); ++s) pts.emplace_back(sizes[s], t[s]);
      fits.push_back(loglog_slope(pts));
      ends.push_back(std::log(t.back() / t.front()) / std::log(sizes.back() / sizes.front()));
    }
  }
  for (size_t s = 0; s < models.size(); ++s) {
    st.counters["N" + std::to_string(s)] = sizes[s];
    st.counters["t" + std::to_string(s) + "_s"] = median(times[s]);
  }
  std::vector<std::pair<double, double>> cold;
  for (size_t s = 0; s < sizes.size(); ++s) cold.emplace_back(sizes[s], first[s]);
  st.counters["first_exp_fit"] = loglog_slope(cold);
  for (size_t s = 0; s < models.size(); ++s)
    st.counters["first" + std::to_string(s) + "_s"] = first[s];
  st.counters["exp_fit_median"] = median(fits);
  st.counters["exp_fit_min"] = *std::min_element(fits.begin(), fits.end());
  st.counters["exp_fit_max"] = *std::max_element(fits.begin(), fits.end());
  st.counters["exp_ends_median"] = median(ends);
  st.counters["exp_ends_min"] = *std::min_element(ends.begin(), ends.end());
  st.counters["exp_ends_max"] = *std::max_element(ends.begin(), ends.end());
}
BENCHMARK(BM_StaticGrowthInterleaved)
    ->Args({1, 5})->Args({2, 5})->Args({0, 3})
    ->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

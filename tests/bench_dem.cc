// DEM benchmarks (Google Benchmark; build Release, run `make bench` or build/bin/bench_dem).
// Targets (issue 2): static fixed_beam (~1.3k particles) <= 20 ms, with spacing 0.025 m
// (~20k particles) <= 1 s; bond detection for 10^6 particles <= 1 s.
#include <benchmark/benchmark.h>

#include "dem/explicit.h"
#include "dem/model.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

Scene fixed_beam(double spacing) { return test::fixed_beam_scene(spacing); }

// The whole static pipeline: packing, bonds, model, mechanism checks, assembly,
// factorisation, solve, bond and particle stresses, metrics.
void BM_StaticFixedBeam(benchmark::State& st) {
  const Scene s = fixed_beam(st.range(0) * 1e-3);
  int particles = 0;
  for (auto _ : st) {
    const Result r = run_static(s, 0.715);
    particles = r.particles;
    benchmark::DoNotOptimize(r.metrics);
  }
  st.counters["particles"] = particles;
}
BENCHMARK(BM_StaticFixedBeam)->Arg(100)->Arg(25)->Unit(benchmark::kMillisecond);

// Only the solve (assembly of the free-free block, LDL^T, back-substitution).
void BM_SolveOnlyFixedBeam(benchmark::State& st) {
  const Model m = build_model(fixed_beam(st.range(0) * 1e-3), 0.715);
  for (auto _ : st) benchmark::DoNotOptimize(solve_static(m));
  st.counters["dofs"] = m.dofs();
}
BENCHMARK(BM_SolveOnlyFixedBeam)->Arg(100)->Arg(25)->Unit(benchmark::kMillisecond);

// Bond detection on a square_centered-like packing of 10^6 discs (a 707 x 707 grid
// plus centre discs would be 10^6 discs; a hexagonal packing of 10^6 discs is used).
void BM_BondDetection(benchmark::State& st) {
  const double spacing = 0.01;
  const int target = static_cast<int>(st.range(0));
  const double side = std::sqrt(target * spacing * spacing * std::sqrt(3.0) / 2.0);
  const double width = std::round(side / spacing) * spacing;
  const Particles p = make_packing(Packing::hexagonal, {width, side, 1.0}, spacing);
  size_t bonds = 0;
  for (auto _ : st) {
    const BondList b = detect_bonds(p, 0.02);
    bonds = b.i.size();
    benchmark::DoNotOptimize(b.i.data());
  }
  st.counters["particles"] = p.size();
  st.counters["bonds"] = static_cast<double>(bonds);
}
BENCHMARK(BM_BondDetection)->Arg(1000000)->Unit(benchmark::kMillisecond);

// Explicit step kernel: f = K w over a square_centered lattice, one pass = one update of every
// bond. Counter bond_updates/s = bonds * passes / second. Arg: spacing in micrometres of a
// 6 m x 1 m square_centered beam (20 mm: 90k bonds; 12.5 mm: 231k bonds), then threads.
void BM_BondKernel(benchmark::State& st) {
  const Model m = build_model(fixed_beam(st.range(0) * 1e-6), 0.715);
  const BondKernel k = BondKernel::build(m);
  const int threads = static_cast<int>(st.range(1));
  Eigen::VectorXd w = Eigen::VectorXd::Random(m.dofs()) * 1e-4, f(m.dofs());
  for (auto _ : st) {
    k.apply(w.data(), f.data(), threads);
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  st.counters["bonds"] = k.size();
  st.counters["bond_updates/s"] =
      benchmark::Counter(static_cast<double>(k.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_BondKernel)->Args({20000, 1})->Args({12500, 1})->Args({12500, 2})->UseRealTime();

// A full explicit time step (kernel plus the velocity-Verlet update) through integrate().
void BM_ExplicitStep(benchmark::State& st) {
  const Model m = build_model(fixed_beam(st.range(0) * 1e-6), 0.715);
  const BondKernel k = BondKernel::build(m);
  const int threads = static_cast<int>(st.range(1));
  const ExplicitSystem sys = explicit_system(m, k, threads);
  ExplicitOptions o;
  o.dt = 1e-7;  // tiny: stays stable without a spectrum estimate
  o.residual_tol = 0;
  o.max_steps = 100;
  o.check_every = 100;
  o.threads = threads;  // the vector updates too, as run_explicit does (not only the kernel)
  for (auto _ : st) {
    Eigen::VectorXd u, v;
    integrate(sys, o, u, v);
    benchmark::DoNotOptimize(u.data());
  }
  st.counters["bond_updates/s"] = benchmark::Counter(100.0 * k.size(),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ExplicitStep)->Args({20000, 1})->Args({12500, 1})->Args({12500, 2})->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Explicit fixed_beam to a 1e-6 residual (spectrum estimate included) against its static solve.
void BM_ExplicitFixedBeamToStatic(benchmark::State& st) {
  const Scene s = fixed_beam(0.1);
  long steps = 0;
  double optimal = 0;
  for (auto _ : st) {
    const ExplicitRun r = run_explicit(s, 0.715, Integrator::central_difference, 1);
    steps = r.stats.steps;
    optimal = optimal_steps(r.spectrum.omega_min, r.spectrum.omega_max, 1e-6);
  }
  st.counters["steps"] = steps;
  st.counters["optimal_steps"] = optimal;
}
BENCHMARK(BM_ExplicitFixedBeamToStatic)->Unit(benchmark::kMillisecond);

}  // namespace

// DEM benchmarks (Google Benchmark; build Release, run `make bench` or build/bin/bench_dem).
// Targets (issue 2): static fixed_beam (~1.3k particles) <= 20 ms, with spacing 0.025 m
// (~20k particles) <= 1 s; bond detection for 10^6 particles <= 1 s.
#include <benchmark/benchmark.h>

#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsSolver.h>

#include "dem/explicit.h"
#include "dem/model.h"
#include "dem/spd_factor.h"
#include "dem/stress.h"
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

// The particles' power tiles (the areas of the particle-average stress, dem/stress.h) of the
// fixed beam with n cells across the depth, each packing (0 square, 1 square_centered,
// 2 hexagonal): part of every model's build.
void BM_PowerTiles(benchmark::State& st) {
  Scene s = fixed_beam(1.0 / static_cast<double>(st.range(0)));
  s.dem.packing = static_cast<Packing>(st.range(1));
  const Model m = build_model(s, 0.715);
  for (auto _ : st) benchmark::DoNotOptimize(power_tiles(m.particles, m.body).area.data());
  st.counters["particles"] = m.particles.size();
}
BENCHMARK(BM_PowerTiles)->Args({160, 0})->Args({160, 1})->Args({160, 2})
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)->Unit(benchmark::kSecond);

// Only the solve (assembly of the free-free block, LDL^T, back-substitution).
void BM_SolveOnlyFixedBeam(benchmark::State& st) {
  const Model m = build_model(fixed_beam(st.range(0) * 1e-3), 0.715);
  for (auto _ : st) benchmark::DoNotOptimize(solve_static(m));
  st.counters["dofs"] = m.dofs();
}
BENCHMARK(BM_SolveOnlyFixedBeam)->Arg(100)->Arg(50)->Arg(25)->Unit(benchmark::kMillisecond);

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

// ---------------------------------------------------------------------------------------------
// Issue 13, old against new in one run (README, "Performance").

namespace {

// The fixed beam (6 m x 1 m, square_centered) with n cells across the depth: n = 40, 80, 160,
// 289 give 19 481, 77 361, 308 321 and about 10^6 particles.
// The direct solve unless a benchmark asks for the iterative one ("auto" would take it at 1M).
Model beam_cells(int n) {
  Model m = build_model(fixed_beam(1.0 / n), 0.715);
  m.static_solver = DemStaticSolver::direct;
  return m;
}

// The static solve. Arg 1 = 0: what it was before issue 13 (Eigen SimplicialLDLT of the same
// assembled free-free block, the solve and one refinement step, as the cherry-picked 4328c69);
// 1: solve_static now (CHOLMOD LL^T, the same refinement and backward error).
void BM_StaticSolveOldNew(benchmark::State& st) {
  const Model m = beam_cells(static_cast<int>(st.range(0)));
  const bool now = st.range(1) == 1;
  for (auto _ : st) {
    if (now) {
      benchmark::DoNotOptimize(solve_static(m));
      continue;
    }
    std::vector<int> reduced(m.dofs(), -1);
    int nf = 0;
    for (int d = 0; d < m.dofs(); ++d)
      if (!m.held[d]) reduced[d] = nf++;
    const Eigen::SparseMatrix<double> K = assemble_free_lower(m, reduced, nf);
    Eigen::VectorXd rhs(nf);
    for (int d = 0; d < m.dofs(); ++d)
      if (reduced[d] >= 0) rhs[reduced[d]] = m.f_ext[d];
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt(K);
    Eigen::VectorXd x = ldlt.solve(rhs);
    const Eigen::VectorXd r = rhs - K.selfadjointView<Eigen::Lower>() * x;
    x += ldlt.solve(r);
    benchmark::DoNotOptimize(x.data());
  }
  st.counters["particles"] = m.particles.size();
  st.counters["dofs"] = m.dofs();
}
BENCHMARK(BM_StaticSolveOldNew)
    ->Args({40, 0})->Args({40, 1})->Args({80, 0})->Args({80, 1})->Args({160, 0})->Args({160, 1})
    ->Args({289, 1})
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)->Unit(benchmark::kSecond);

// The static solve, direct against iterative (issue 13: "grows no worse than N^1.15 ... <= half
// today's time at 308k particles"). Arg 1 = 0: solve_static as today (CHOLMOD LL^T, supernodal here,
// one refinement step); 1: dem.static_solver = "amg" (PCG + Trilinos ML smoothed aggregation,
// dem/static_amg.h: assembly of all DOFs, hierarchy, the iteration to a relative energy error
// of 1e-10 and the point-compliance solve of its error bar). Counters: PCG iterations, the
// stated relative error bar of the translations, and their error against the direct solution.
void BM_StaticSolveDirectAmg(benchmark::State& st) {
  Model m = beam_cells(static_cast<int>(st.range(0)));
  // Arg 1 = 2: the iterative solve timed alone (no direct reference, for repeated passes).
  const bool amg = st.range(1) >= 1, check = st.range(1) == 1;
  const Eigen::VectorXd ref = check ? solve_static(m) : Eigen::VectorXd();
  if (amg) m.static_solver = DemStaticSolver::amg;
  StaticSolveInfo info;
  Eigen::VectorXd u;
  for (auto _ : st) {
    u = solve_static(m, &info);
    benchmark::DoNotOptimize(u.data());
  }
  st.counters["particles"] = m.particles.size();
  st.counters["dofs"] = m.dofs();
  if (amg) {
    st.counters["iterations"] = info.iterations;
    st.counters["setup_s"] = info.setup_s;
    st.counters["iterate_s"] = info.iterate_s;
    st.counters["stated_rel_error"] = info.iterative_error;
    if (!check) return;
    double en = 0, un = 0;  // translations, as the stated bar (dem/static_amg.h)
    for (int d = 0; d < m.dofs(); ++d)
      if (d % 3 != 2) {
        en = std::max(en, std::abs(u[d] - ref[d]));
        un = std::max(un, std::abs(ref[d]));
      }
    st.counters["rel_error_vs_direct"] = en / un;
  } else {
    st.counters["refinement_change"] = info.refinement_change;
  }
}
BENCHMARK(BM_StaticSolveDirectAmg)
    ->Args({40, 0})->Args({40, 1})->Args({80, 0})->Args({80, 1})->Args({160, 0})->Args({160, 1})
    ->Args({289, 0})->Args({289, 1})->Args({40, 2})->Args({160, 2})->Args({289, 2})
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)->Unit(benchmark::kSecond);

// The factorisation alone with CHOLMOD's own counts (flops, nonzeros of L) per size: the growth
// the static solve can have at all. Nested dissection, the best ordering known for a 2D grid
// graph, costs O(N^1.5) flops and O(N log N) fill (George 1973); the counters show what the
// default ordering reaches on the beam, so a time growth below the flops' is memory-bound work.
void BM_StaticFactorCounts(benchmark::State& st) {
  const Model m = beam_cells(static_cast<int>(st.range(0)));
  std::vector<int> reduced(m.dofs(), -1);
  int nf = 0;
  for (int d = 0; d < m.dofs(); ++d)
    if (!m.held[d]) reduced[d] = nf++;
  const Eigen::SparseMatrix<double> K = assemble_free_lower(m, reduced, nf);
  double fl = 0, lnz = 0;
  for (auto _ : st) {
    const SpdFactor f(K, "bench");
    fl = f.flops();
    lnz = f.factor_nonzeros();
  }
  st.counters["particles"] = m.particles.size();
  st.counters["flops"] = fl;
  st.counters["lnz"] = lnz;
  {  // which ordering CHOLMOD's default kept (its code: 0 natural, 2 AMD, 3 METIS, 4 NESDIS)
    const SpdFactor f(K, "bench");
    st.counters["ordering"] = f.ordering();
  }
  st.counters["flop_rate"] = benchmark::Counter(fl, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StaticFactorCounts)->Arg(40)->Arg(80)->Arg(160)->Arg(289)
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)->Unit(benchmark::kSecond);

// The spectrum before issue 13: omega_max by Lanczos (Spectra, tolerance 1e-4, matrix-free),
// omega_min by Lanczos on K^-1 with Eigen's SimplicialLDLT.
struct OldScaled {
  using Scalar = double;
  const BondKernel* kernel;
  std::vector<int> free;
  Eigen::VectorXd inv_sqrt_m;
  mutable Eigen::VectorXd w, f;
  Eigen::Index rows() const { return static_cast<Eigen::Index>(free.size()); }
  Eigen::Index cols() const { return rows(); }
  void perform_op(const double* x, double* y) const {
    w.setZero();
    for (size_t q = 0; q < free.size(); ++q) w[free[q]] = inv_sqrt_m[q] * x[q];
    kernel->apply(w.data(), f.data(), 1);
    for (size_t q = 0; q < free.size(); ++q) y[q] = inv_sqrt_m[q] * f[free[q]];
  }
};
struct OldInverse {
  using Scalar = double;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower>* ldlt;
  Eigen::VectorXd sqrt_m;
  Eigen::Index rows() const { return sqrt_m.size(); }
  Eigen::Index cols() const { return rows(); }
  void perform_op(const double* x, double* y) const {
    const Eigen::VectorXd b = sqrt_m.cwiseProduct(Eigen::Map<const Eigen::VectorXd>(x, rows()));
    Eigen::Map<Eigen::VectorXd>(y, rows()) = sqrt_m.cwiseProduct(ldlt->solve(b));
  }
};
Spectrum old_spectrum(const Model& m, const BondKernel& kernel) {
  Spectrum sp;
  const ExplicitSystem sys = explicit_system(m, kernel, 1);
  OldScaled op;
  op.kernel = &kernel;
  op.w = Eigen::VectorXd::Zero(m.dofs());
  op.f = Eigen::VectorXd::Zero(m.dofs());
  std::vector<double> ism;
  for (int d = 0; d < m.dofs(); ++d)
    if (sys.inv_mass[d] > 0) {
      op.free.push_back(d);
      ism.push_back(std::sqrt(sys.inv_mass[d]));
    }
  op.inv_sqrt_m = Eigen::Map<Eigen::VectorXd>(ism.data(), static_cast<Eigen::Index>(ism.size()));
  const Eigen::Index nf = op.rows();
  {
    Spectra::SymEigsSolver<OldScaled> eigs(op, 1, std::min<Eigen::Index>(nf, 20));
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestAlge, 5000, 1e-4);
    sp.omega_max = std::sqrt(eigs.eigenvalues()[0]);
  }
  std::vector<int> reduced(m.dofs(), -1);
  for (Eigen::Index q = 0; q < nf; ++q) reduced[op.free[q]] = static_cast<int>(q);
  const Eigen::SparseMatrix<double> K = assemble_free_lower(m, reduced, static_cast<int>(nf));
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt(K);
  OldInverse inv;
  inv.ldlt = &ldlt;
  inv.sqrt_m = op.inv_sqrt_m.cwiseInverse();
  Spectra::SymEigsSolver<OldInverse> eigs(inv, 1, std::min<Eigen::Index>(nf, 20));
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, 1000, 1e-6);
  sp.omega_min = 1.0 / std::sqrt(eigs.eigenvalues()[0]);
  return sp;
}

// The axial column (1 m x 2 m, square packing) at spacing 1/224 m: 101 025 particles, 201 376
// bonds (the issue's ~100k-particle, ~200k-bond lattice).
Scene column_224() {
  Scene s;
  s.file = s.name = "column_224";
  s.geometry = {1.0, 2.0, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.material.density = 2500.0;
  s.supports[static_cast<int>(Edge::bottom)] = SupportKind::fixed;
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, -15e6}, true};
  s.dem.packing = Packing::square;
  s.dem.spacing = 1.0 / 224;
  s.dem.lambdas = {1.0};
  s.dem.max_particles = 2000000;
  return s;
}

// The spectrum alone, old (0) against new (1), on the column.
void BM_SpectrumOldNew(benchmark::State& st) {
  const Model m = build_model(column_224(), 1.0);
  const BondKernel k = BondKernel::build(m);
  Spectrum sp;
  for (auto _ : st) sp = st.range(0) == 0 ? old_spectrum(m, k) : estimate_spectrum(m, k);
  st.counters["omega_max"] = sp.omega_max;
  st.counters["omega_min"] = sp.omega_min;
  st.counters["bonds"] = k.size();
}
BENCHMARK(BM_SpectrumOldNew)->Arg(0)->Arg(1)->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(true)->Unit(benchmark::kSecond);

// The whole run_explicit of the column (model, kernel, spectrum, integration, post-processing)
// on range(0) threads, to 1e-6 or stopped at range(1) steps (0: no cap): the parts' times as
// counters, so a capped run's per-step time gives the speed-up of a full one (31 740 steps).
void BM_ExplicitColumn(benchmark::State& st) {
  Scene s = column_224();
  if (st.range(1) > 0) s.dem.max_steps = st.range(1);
  const int threads = static_cast<int>(st.range(0));
  ExplicitRun r;
  for (auto _ : st) r = run_explicit(s, 1.0, Integrator::central_difference, threads);
  st.counters["steps"] = r.stats.steps;
  st.counters["spectrum_s"] = r.spectrum.wall_s;
  st.counters["integration_s"] = r.stats.wall_s;
  st.counters["spectrum/integration"] = r.spectrum.wall_s / r.stats.wall_s;
  st.counters["per_step_ms"] = 1e3 * r.stats.wall_s / r.stats.steps;
  st.counters["other_s"] = r.result.wall_s - r.spectrum.wall_s - r.stats.wall_s;
  st.counters["converged"] = r.stats.converged;
}
BENCHMARK(BM_ExplicitColumn)->Args({1, 0})->Args({2, 0})->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(true)->UseRealTime()->Unit(benchmark::kSecond);
// Capped at 3 000 steps (the parts of a run in about 10 s).
BENCHMARK(BM_ExplicitColumn)->Args({1, 3000})->Args({2, 3000})->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(false)->UseRealTime()->Unit(benchmark::kSecond);

}  // namespace

// Shared main of the benchmarks: huge pages as bbm asks for them, and an allocator that keeps
// every freed block (dem/alloc_tuning.h, tune_allocator_for_repeated_solves: bbm keeps only
// blocks up to 256 MiB), so the figures are those of repeated solves on warm pages at every
// size, not of first-touch page faults. A single cold run's cost is measured whole-process.
#include <benchmark/benchmark.h>

#include "dem/alloc_tuning.h"
#include "dem/thread_tuning.h"

int main(int argc, char** argv) {
  // The two-thread benchmarks wait as bbm's threads do (dem/thread_tuning.h).
  const bool passive = bbm::add_passive_wait_policy();
  if (bbm::add_huge_pages_tunable() || passive) bbm::reexec_self(argv);
  bbm::tune_allocator_for_repeated_solves();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Shared main of the benchmarks: huge pages as bbm asks for them, and an allocator that keeps
// every freed block (dem/alloc_tuning.h, tune_allocator_for_repeated_solves: bbm keeps only
// blocks up to 256 MiB), so the figures are those of repeated solves on warm pages at every
// size, not of first-touch page faults. A single cold run's cost is measured whole-process.
#include <benchmark/benchmark.h>

#include "dem/alloc_tuning.h"

int main(int argc, char** argv) {
  bbm::request_huge_pages(argv);
  bbm::tune_allocator_for_repeated_solves();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

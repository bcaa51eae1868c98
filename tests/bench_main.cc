// Shared main of the benchmarks: the allocator keeps freed memory and asks for huge pages as bbm
// does (dem/alloc_tuning.h), so the figures are those of repeated solves in bbm's process, not
// of first-touch page faults.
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

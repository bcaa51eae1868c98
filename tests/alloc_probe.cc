// ctest `allocator_keeps_large_blocks` (label unit): after tune_allocator_for_repeated_solves(),
// a block of the size a 1M-particle solve holds (600 MiB, above the 256 MiB limit the tuning
// had before) comes from the heap, not from a mapping of its own, and stays in the process when
// freed, so the next solve reuses its pages (dem/alloc_tuning.h). glibc's own counters say where
// it came from: hblkhd is the bytes in mmap()ed blocks, arena the heap's size.
//
// A program of its own, not a GoogleTest: the test binaries link Open MPI, whose memory hooks
// set glibc's mapping limits themselves, so there any tuning would look right. This program
// links nothing but the C++ runtime, as bbm and the benchmarks do until a solve loads MPI.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>

#include "dem/alloc_tuning.h"

int main() {
#if defined(__SANITIZE_ADDRESS__)
  std::puts("skipped: AddressSanitizer's allocator is not glibc's");
  return 77;
#else
  bbm::tune_allocator_for_repeated_solves();
  const size_t bytes = size_t{600} << 20;
  const size_t mapped_before = mallinfo2().hblkhd;
  char* p = static_cast<char*>(std::malloc(bytes));
  if (!p) {
    std::puts("FAIL: 600 MiB could not be allocated");
    return 1;
  }
  p[0] = p[bytes - 1] = 1;
  asm volatile("" : : "g"(p) : "memory");  // the block escapes: the compiler may not elide it
  const size_t mapped = mallinfo2().hblkhd - mapped_before, heap = mallinfo2().arena;
  std::free(p);
  const size_t kept = mallinfo2().arena;
  std::printf("600 MiB block: %zu bytes mapped on their own, heap %zu bytes, %zu after free\n",
              mapped, heap, kept);
  int failures = 0;
  if (mapped != 0) ++failures, std::puts("FAIL: the block was mapped on its own");
  if (heap < bytes) ++failures, std::puts("FAIL: the heap does not hold the block");
  if (kept < bytes) ++failures, std::puts("FAIL: the freed heap was given back to the kernel");
  return failures ? 1 : 0;
#endif
}

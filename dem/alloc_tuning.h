// Allocator tuning for programs that solve many models in one process (the CLI, benchmarks).
//
// Why: on the virtual machines this suite runs on, the first touch of a fresh 4 KiB page costs
// about 10 us (measured: 64 MiB touched in ~155 ms). glibc returns large blocks (> 128 KiB) to
// the kernel on free, so every solve pays those faults again. Keeping freed memory in the
// process makes repeated solves touch warm pages. Programs call this once at start; the library
// itself never changes process-wide settings.
#pragma once

#include <malloc.h>

namespace bbm {

inline void tune_allocator_for_repeated_solves() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // serve blocks up to 256 MiB from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // and do not give freed heap back to the kernel
  mallopt(M_TOP_PAD, 16 << 20);          // grow the heap in 16 MiB steps
}

}  // namespace bbm

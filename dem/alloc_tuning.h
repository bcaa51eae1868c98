// Allocator tuning for programs that solve many models in one process (the CLI, benchmarks).
//
// Why: on the virtual machines this suite runs on, the first touch of a fresh 4 KiB page costs
// about 10 us (measured: 64 MiB touched in ~155 ms). glibc returns large blocks (> 128 KiB by
// default) to the kernel on free, so every solve pays those faults again. Keeping freed memory
// in the process makes repeated solves touch warm pages. Programs call this once at start; the library
// itself never changes process-wide settings.
//
// A single large solve touches its memory once, and there the page size is what counts: a
// 2 MiB transparent huge page takes one fault where 4 KiB pages take 512. The static solve at
// 308k particles touches about 1.6 GB (README, "Performance": 400 k faults, a third of the
// multigrid solve's time on the project VM). glibc's allocator asks the kernel for huge pages
// (madvise(MADV_HUGEPAGE) on the heap and on large blocks) only when the process starts with
// the tunable glibc.malloc.hugetlb=1 in GLIBC_TUNABLES, which it reads before main; so
// request_huge_pages() re-executes the program once with the tunable added.
#pragma once

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace bbm {

// bbm: blocks up to 256 MiB from the heap, and freed heap kept up to 1 GiB, so that the many
// small and middle-sized solves of verify, study and the FEM's levels reuse warm pages, while a
// single large solve's biggest arrays are mapped on their own and given back when freed. The
// repeated-solve setting below was tried for bbm too: a whole `bbm run` of 1M particles (one
// solve) took 1.13x as long (0.94-1.22, 3 pairs) with 5 % more peak memory (README,
// "Performance", 2026-12-15 third session), so bbm keeps this one.
inline void tune_allocator_for_the_cli() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // serve blocks up to 256 MiB from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // and keep up to 1 GiB of freed heap
  mallopt(M_TOP_PAD, 16 << 20);          // grow the heap in 16 MiB steps
}

// The benchmarks, which time the same solve again and again: every block below 2 GiB from the
// heap, and the heap never trimmed, so every size's repetitions touch warm pages. Under the
// CLI's limits the 1M-particle solve's matrix values (about 500 MB) and Epetra's and ML's
// arrays exceed 256 MiB: each repetition got them fresh from the kernel and cleared their pages
// (`perf`: clear_page 20 % of the process) while the smaller sizes reused theirs, which put
// first-touch cost into the measured growth with size (the AMG growth benchmark's system time:
// 28 s under the CLI's limits, 6 s under these). The price: the process keeps its high-water
// heap until it exits, and a hole too small for a later block can raise the peak (+5 % at 1M).
inline void tune_allocator_for_repeated_solves() {
  mallopt(M_MMAP_THRESHOLD, 2147483647);  // the largest value mallopt takes (an int)
  mallopt(M_TRIM_THRESHOLD, -1);          // read as SIZE_MAX: never give the heap back
  mallopt(M_TOP_PAD, 16 << 20);           // grow the heap in 16 MiB steps
}

// GLIBC_TUNABLES with glibc.malloc.hugetlb=1 added to what the user set (their other tunables
// kept); empty when nothing is to be added: the user already chose a hugetlb value.
inline std::string tunables_with_huge_pages(const char* current) {
  const std::string cur = current ? current : "";
  if (cur.find("glibc.malloc.hugetlb=") != std::string::npos) return "";
  return cur.empty() ? "glibc.malloc.hugetlb=1" : cur + ":glibc.malloc.hugetlb=1";
}

// Whether the kernel gives huge pages to a region that asks for them: THP "always" or
// "madvise" (Debian's default), not "never" or a kernel without THP.
inline bool kernel_offers_huge_pages() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  if (!std::getline(in, line)) return false;
  return line.find("[never]") == std::string::npos;
}

// Adds the tunable to this process's environment when the kernel offers huge pages and the user
// did not decide (no THP, the user set hugetlb themselves, BBM_NO_HUGE_PAGES=1, under
// AddressSanitizer, whose allocator is not glibc's: nothing added); true when it added it, and
// the program must then re-execute itself (reexec_self) for glibc to read it.
inline bool add_huge_pages_tunable() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#else
  const char* off = std::getenv("BBM_NO_HUGE_PAGES");
  if (off && std::strcmp(off, "0") != 0) return false;
  const std::string t = tunables_with_huge_pages(std::getenv("GLIBC_TUNABLES"));
  if (t.empty() || !kernel_offers_huge_pages()) return false;
  return ::setenv("GLIBC_TUNABLES", t.c_str(), 1) == 0;
#endif
}

// Re-executes this program (same arguments, the environment as it now is); returns only when
// the exec failed: then it marks the attempt so that nothing tries again, and the process runs
// on as it is. Call first in main, before any thread or library starts.
inline void reexec_self(char** argv) {
  ::execv("/proc/self/exe", argv);
  ::setenv("BBM_NO_HUGE_PAGES", "1", 1);
}

// Re-executes this program with the tunable added when add_huge_pages_tunable adds it.
inline void request_huge_pages(char** argv) {
  if (add_huge_pages_tunable()) reexec_self(argv);
}

}  // namespace bbm

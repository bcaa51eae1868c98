// Threads that never make a run slower on a shared machine (issue 27).
//
// Why: a time step of the explicit loop (dem/integrate.cc) passes several OpenMP barriers (the
// kernel's three phases and the end of its parallel region, the vector passes). libgomp lets
// a thread that reaches a barrier first spin for up to GOMP_SPINCOUNT iterations (300 000 by
// default, a few milliseconds) before it sleeps on a futex. On a machine whose cores are busy,
// the thread it waits for has been descheduled for a competing process; the spinning thread
// burns a core meanwhile, and the scheduler charges the spin to this process, so each barrier
// can cost a scheduling quantum. Measured on the 2-core VM (README, "Performance"; one core
// held by a busy loop, two compilers running): two threads with libgomp's default spin took
// 5.5x the wall time and 8.5x the CPU time of one thread; waiting passively, 0.53x the wall.
// A thread that sleeps at once (OMP_WAIT_POLICY=passive) gives its core back and is woken by
// the last thread to arrive.
//
// libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, when it is loaded, before main; so the
// program re-executes itself with the policy added (as for huge pages, dem/alloc_tuning.h),
// once. A policy or spin count the user set is kept. The threads' results are bitwise the same
// on any count (DEVELOPERS.md, "Determinism"); the policy changes only how a thread waits.
#pragma once

#include <sched.h>

#include <algorithm>
#include <cstdlib>

namespace bbm {

// Sets OMP_WAIT_POLICY=passive in this process's environment unless the user chose a policy or
// a spin count; true when it did (the caller re-executes so that libgomp reads it).
inline bool add_passive_wait_policy() {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return false;
  return ::setenv("OMP_WAIT_POLICY", "passive", 1) == 0;
}

// No more threads than the processors this process may run on (sched_getaffinity: a taskset or
// a container's cpuset); a thread beyond them can only wait for a core.
inline int usable_threads(int requested) {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) != 0) return requested;
  return std::max(1, std::min(requested, CPU_COUNT(&set)));
}

}  // namespace bbm

// The FEM stack (deal.II, Trilinos, PETSc, p4est, MPI: about 160 MiB of shared libraries) as the
// CLI reaches it: loaded on first use, never at start-up.
//
// libbbm_fem.so (fem_reference/plane_elasticity*.cc, bearings.cc) is dlopen()ed by the first
// call that needs a FEM solve; `bbm run --only dem`, `calibrate`, `help` and `--version` never
// load it, nor does a serial study whose every level (and field) comes from the level cache
// (tests/test_fem_stack.cc, FemStack.*, and FemCache.AWarmCacheLoadsNoFemLibrary read the
// loader's trace of a child). Under mpirun MPI starts with the first FEM solve, not before: a
// DEM-only command under mpirun starts no MPI, and its ranks know who they are from the
// launcher's environment (only rank 0 writes). Plain C++, no deal.II: compare/ and the bbm
// executable include this header.
#pragma once

#include <set>
#include <string>

#include "fem_reference/fem.h"
#include "fem_reference/study.h"

namespace bbm::fem::stack {

// Records main's argc/argv for a later MPI_Init; on destruction finalises MPI if a FEM solve
// started it. One per process, in main.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

// fem::converge and fem::solve_level, through the loaded library (MPI started first when
// launched by mpirun). Throw SolverError naming the library when it cannot be loaded. In one
// process (no mpirun) converge runs here (study.h) and loads the library on its first solve or
// field write that the cache cannot answer; under MPI, where every rank holds a piece of the
// mesh and no cache is used (compare/answer_fem.cc), it runs inside the library.
Study converge(const Scene& s, const SolveOptions& o, const MetricFn& metrics,
               const std::set<std::string>& stop_on, int first_level = 0,
               const LevelCache* cache = nullptr);
LevelSolution solve_level(const Scene& s, int level, const SolveOptions& o);

// fem::solves_performed of the loaded library (0 while it is not loaded: nothing was solved).
long solves_performed();

// MPI rank and size: from MPI once started, from mpirun's environment (OMPI_COMM_WORLD_*,
// PMIX_RANK, PMI_RANK / PMI_SIZE) before, 0 and 1 in a plain process.
int rank();
int size();

// Whether this process has loaded libbbm_fem.so (tests, --only dem).
bool loaded();

}  // namespace bbm::fem::stack

// The table libbbm_fem.so hands the loader (fem_reference/entry.cc). Same compiler, same
// headers on both sides (one build), so C++ types cross it.
namespace bbm::fem {
struct StackApi {
  int version;  // kStackApiVersion
  Study (*converge)(const Scene&, const SolveOptions&, const MetricFn&,
                    const std::set<std::string>&, int, const LevelCache*);
  LevelSolution (*solve_level)(const Scene&, int, const SolveOptions&);
  long (*solves_performed)();
  std::unique_ptr<LevelSolver> (*make_solver)(const Scene&, const SolveOptions&);
  void* (*start_mpi)(int* argc, char*** argv);  // a MpiSession, forced on
  void (*stop_mpi)(void* session);
  int (*rank)();
  int (*size)();
  bool (*mpi_active)();  // MPI initialised and not finalised (by anyone: a test main too)
};
constexpr int kStackApiVersion = 3;
}  // namespace bbm::fem

extern "C" const bbm::fem::StackApi* bbm_fem_stack_api();

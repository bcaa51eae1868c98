// The lazy loader of libbbm_fem.so (fem_reference/stack.h). No deal.II here.
#include "fem_reference/stack.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "cases/errors.h"

#ifndef BBM_FEM_LIBRARY
#define BBM_FEM_LIBRARY "libbbm_fem.so"
#endif

namespace bbm::fem::stack {

namespace fs = std::filesystem;

namespace {

int* g_argc = nullptr;
char*** g_argv = nullptr;
void* g_mpi = nullptr;  // the MpiSession a FEM solve started under mpirun
const StackApi* g_api = nullptr;
std::mutex g_mutex;

bool launched_by_mpirun() {  // as fem_reference/plane_elasticity.cc decides
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") ||
         std::getenv("PMIX_RANK");
}

int env_int(std::initializer_list<const char*> names, int fallback) {
  for (const char* n : names)
    if (const char* v = std::getenv(n)) return std::atoi(v);
  return fallback;
}

// Beside this executable (build/bin/../lib, where CMake puts it), else where it was built.
std::string library_path() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path p = exe.parent_path().parent_path() / "lib" / fs::path(BBM_FEM_LIBRARY).filename();
    if (fs::exists(p, ec)) return p.string();
  }
  return BBM_FEM_LIBRARY;
}

const StackApi& api() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_api) return *g_api;
  const std::string path = library_path();
  // RTLD_GLOBAL: deal.II's plugins (and Open MPI's components) find their symbols.
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!h) throw SolverError("FEM: cannot load the FEM library " + path + ": " + dlerror());
  using Entry = const StackApi* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(h, "bbm_fem_stack_api"));
  if (!entry) throw SolverError("FEM: " + path + " has no bbm_fem_stack_api");
  const StackApi* a = entry();
  if (a->version != kStackApiVersion)
    throw SolverError("FEM: " + path + " is of another build (API version " +
                      std::to_string(a->version) + ", expected " +
                      std::to_string(kStackApiVersion) + ")");
  g_api = a;
  return *g_api;
}

}  // namespace

Session::Session(int& argc, char**& argv) {
  g_argc = &argc;
  g_argv = &argv;
}

Session::~Session() {
  if (g_mpi) g_api->stop_mpi(g_mpi);
  g_mpi = nullptr;
}

namespace {
// The library, with MPI started when mpirun launched us (deal.II's parallel solve needs it).
const StackApi& ready() {
  const StackApi& a = api();
  if (!g_mpi && launched_by_mpirun() && !a.mpi_active()) {
    static int argc0 = 0;
    static char** argv0 = nullptr;
    g_mpi = a.start_mpi(g_argc ? g_argc : &argc0, g_argv ? g_argv : &argv0);
  }
  return a;
}
}  // namespace

Study converge(const Scene& s, const SolveOptions& o, const MetricFn& metrics,
               const std::set<std::string>& stop_on, int first_level, const LevelCache* cache) {
  // Under MPI every rank solves its piece of the mesh: the study stays inside the library.
  if (launched_by_mpirun() || size() > 1)
    return ready().converge(s, o, metrics, stop_on, first_level, cache);
  // One process: the library is loaded when the study first needs a solver, so a study whose
  // levels all come from the cache costs no deal.II start-up.
  const SolverFactory make = [](const Scene& sc, const SolveOptions& so) {
    return ready().make_solver(sc, so);
  };
  return converge_with(make, s, o, metrics, stop_on, first_level, cache);
}

LevelSolution solve_level(const Scene& s, int level, const SolveOptions& o) {
  return ready().solve_level(s, level, o);
}

long solves_performed() { return g_api ? g_api->solves_performed() : 0; }

int rank() {
  if (g_api && g_api->mpi_active()) return g_api->rank();
  if (!launched_by_mpirun()) return 0;
  return env_int({"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"}, 0);
}

int size() {
  if (g_api && g_api->mpi_active()) return g_api->size();
  if (!launched_by_mpirun()) return 1;
  return env_int({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}, 1);
}

bool loaded() { return g_api != nullptr; }

}  // namespace bbm::fem::stack

// The one symbol the loader (fem_reference/stack.cc) asks libbbm_fem.so for: a table of the
// FEM entry points the CLI uses.
#include <mpi.h>

#include "fem_reference/fem.h"
#include "fem_reference/stack.h"
#include "fem_reference/study.h"

namespace {

void* start_mpi(int* argc, char*** argv) { return new bbm::fem::MpiSession(*argc, *argv, true); }
void stop_mpi(void* s) { delete static_cast<bbm::fem::MpiSession*>(s); }
bool mpi_active() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}

const bbm::fem::StackApi api = {bbm::fem::kStackApiVersion,
                                &bbm::fem::converge,
                                &bbm::fem::solve_level,
                                &bbm::fem::solves_performed,
                                &bbm::fem::make_level_solver,
                                &start_mpi,
                                &stop_mpi,
                                &bbm::fem::MpiSession::rank,
                                &bbm::fem::MpiSession::size,
                                &mpi_active};

}  // namespace

extern "C" const bbm::fem::StackApi* bbm_fem_stack_api() { return &api; }

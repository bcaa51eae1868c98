// libbbm_dem_amg.so: Trilinos ML's smoothed-aggregation multigrid as the preconditioner of the
// DEM's iterative static solve (dem/static_amg.h, through dem/amg_api.h). Loaded on demand: only
// a scene with dem.static_solver = "amg" pays for Trilinos and MPI.
//
// Why these settings (README, "Performance"; the probe that chose them measured 12 PCG
// iterations to a relative energy error of 1e-8 at 19k, 77k and 308k particles):
// - smoothed aggregation with the lattice's rigid-body modes as the near null space (translations
//   and the rotation u = (-y, x), theta = 1): the modes a beam lattice carries at no energy, which
//   the coarse spaces must reproduce for the iteration count to stay bounded as N grows;
// - 3 equations per node (u_x, u_y, theta), so aggregates keep a particle's DOFs together;
// - a Chebyshev smoother (degree 2, before and after): a polynomial of D^-1 K, so the V-cycle is
//   a symmetric operator and CG's theory (the energy-norm bound of dem/static_amg.h) applies;
// - the coarsest level (<= 1000 rows) factorised (Amesos KLU).
// ML is built with MPI here: its matrix lives on MPI_COMM_SELF (one process's solve, under
// mpirun too); MPI is started if nobody has, and finalised at exit.
#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <vector>

#include "Epetra_CrsMatrix.h"
#include "Epetra_Map.h"
#include "Epetra_MpiComm.h"
#include "Epetra_MultiVector.h"
#include "dem/amg_api.h"
#include "ml_MultiLevelPreconditioner.h"
#include "ml_utils.h"

namespace {

void finalize_mpi() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}

void ensure_mpi() {
  int started = 0;
  MPI_Initialized(&started);
  if (started) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  std::atexit(finalize_mpi);
}

struct Amg {
  std::unique_ptr<Epetra_MpiComm> comm;
  std::unique_ptr<Epetra_Map> map;
  std::unique_ptr<Epetra_CrsMatrix> A;
  std::vector<double> null_space;  // ML keeps a pointer to it
  std::unique_ptr<ML_Epetra::MultiLevelPreconditioner> P;
  std::unique_ptr<Epetra_MultiVector> X, Y;
  int n = 0;
};

void* create(int n, const int* ptr, const int* col, const double* val, int block, int modes,
             const double* null_space, char* err, int err_len) {
  try {
    ensure_mpi();
    auto h = std::make_unique<Amg>();
    h->n = n;
    h->comm = std::make_unique<Epetra_MpiComm>(MPI_COMM_SELF);
    h->map = std::make_unique<Epetra_Map>(n, 0, *h->comm);
    std::vector<int> len(n);
    for (int i = 0; i < n; ++i) len[i] = ptr[i + 1] - ptr[i];
    // A view of the caller's rows, not a copy (amg_api.h: they outlive the handle): one process
    // holds all rows, so the column map is the row map and the indices are already local; the
    // rows are sorted and contiguous, so FillComplete neither moves nor reorders them. At 10^6
    // particles the copy cost 0.9-2.4 s and 1 GB of fresh pages (README, "Performance").
    h->A = std::make_unique<Epetra_CrsMatrix>(View, *h->map, *h->map, len.data());
    for (int i = 0; i < n; ++i)
      if (h->A->InsertMyValues(i, len[i], const_cast<double*>(val + ptr[i]),
                               const_cast<int*>(col + ptr[i])) < 0)
        throw std::runtime_error("Epetra refused row " + std::to_string(i));
    if (h->A->FillComplete() != 0) throw std::runtime_error("Epetra FillComplete failed");
    h->null_space.assign(null_space, null_space + static_cast<size_t>(n) * modes);
    // ML draws the start vectors of its eigenvalue estimates (the Chebyshev smoothers' bounds)
    // from one process-wide random stream: reseeded here, every hierarchy is the same one and a
    // second solve of the same model gives the same bits (DEVELOPERS.md, determinism).
    ML_set_random_seed(20261215);
    Teuchos::ParameterList list;
    ML_Epetra::SetDefaults("SA", list);
    list.set("ML output", 0);
    list.set("PDE equations", block);
    list.set("null space: type", "pre-computed");
    list.set("null space: dimension", modes);
    list.set("null space: vectors", h->null_space.data());
    list.set("aggregation: type", "Uncoupled");
    list.set("aggregation: threshold", 0.0);
    list.set("smoother: type", "Chebyshev");
    list.set("smoother: sweeps", 2);
    list.set("smoother: pre or post", "both");
    list.set("coarse: type", "Amesos-KLU");
    list.set("coarse: max size", 1000);
    list.set("max levels", 10);
    h->P = std::make_unique<ML_Epetra::MultiLevelPreconditioner>(*h->A, list, true);
    if (!h->P->IsPreconditionerComputed())
      throw std::runtime_error("ML could not build the multigrid hierarchy");
    h->X = std::make_unique<Epetra_MultiVector>(*h->map, 1);
    h->Y = std::make_unique<Epetra_MultiVector>(*h->map, 1);
    return h.release();
  } catch (const std::exception& e) {
    std::snprintf(err, err_len, "%s", e.what());
  } catch (...) {
    std::snprintf(err, err_len, "an unknown exception from Trilinos ML");
  }
  return nullptr;
}

void apply(void* handle, const double* r, double* z) {
  Amg& h = *static_cast<Amg*>(handle);
  std::memcpy((*h.X)[0], r, sizeof(double) * h.n);
  h.P->ApplyInverse(*h.X, *h.Y);
  std::memcpy(z, (*h.Y)[0], sizeof(double) * h.n);
}

int levels(void* handle) {
  const Amg& h = *static_cast<Amg*>(handle);
  return h.P->GetML()->ML_num_actual_levels;
}

void destroy(void* handle) { delete static_cast<Amg*>(handle); }

const BbmAmgApi kApi = {kBbmAmgApiVersion, create, apply, levels, destroy};

}  // namespace

extern "C" const BbmAmgApi* bbm_dem_amg_api() { return &kApi; }

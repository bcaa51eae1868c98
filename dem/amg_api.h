// The table libbbm_dem_amg.so hands the DEM's iterative static solve (dem/static_amg.h): an
// algebraic multigrid preconditioner (Trilinos ML, smoothed aggregation) of a symmetric matrix.
// Plain C types, so the DEM library includes no Trilinos header and loads the preconditioner's
// stack (Trilinos, Epetra, MPI) only when a scene asks for dem.static_solver = "amg".
#pragma once

extern "C" {

struct BbmAmgApi {
  int version;  // kBbmAmgApiVersion
  // The preconditioner of the symmetric positive definite matrix given in full (both triangles)
  // in compressed rows: n rows, `block` DOFs per node, `modes` near-null-space vectors in
  // column-major order (n x modes). Each row's column indices ascending, rows contiguous; the
  // matrix is viewed, not copied (version 2): ptr, col and val must outlive the handle and not
  // change. Returns nullptr and writes a message to err on failure.
  void* (*create)(int n, const int* ptr, const int* col, const double* val, int block, int modes,
                  const double* null_space, char* err, int err_len);
  void (*apply)(void* handle, const double* r, double* z);  // z = M^-1 r (one V-cycle)
  int (*levels)(void* handle);
  void (*destroy)(void* handle);
};

const BbmAmgApi* bbm_dem_amg_api();

}  // extern "C"

constexpr int kBbmAmgApiVersion = 2;

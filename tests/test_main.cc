// Test main: initialises MPI when the tests are built with it (the FEM reference's parallel
// path needs it; a test run as a single process is then rank 0 of a one-rank world).
#include <gtest/gtest.h>

#ifdef BBM_WITH_MPI
#include <mpi.h>
#endif

int main(int argc, char** argv) {
#ifdef BBM_WITH_MPI
  MPI_Init(&argc, &argv);
#endif
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
#ifdef BBM_WITH_MPI
  MPI_Finalize();
#endif
  return rc;
}

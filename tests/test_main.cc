// Test main: MPI (through deal.II, which also starts p4est and Trilinos) when the test binary is
// started by mpirun; a plain run stays a serial process and pays nothing for MPI.
#include <gtest/gtest.h>

#include "fem_reference/fem.h"

int main(int argc, char** argv) {
  bbm::fem::MpiSession mpi(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

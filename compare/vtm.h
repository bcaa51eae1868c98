// The ParaView bundle of a case: one .vtm naming the DEM's and the FEM's files.
#pragma once

#include <string>
#include <vector>

namespace bbm::compare {

// A .vtm that opens the DEM .vtp and the FEM field in one ParaView session, same coordinates.
// A block of one file is a data set; a block of several (the FEM's MPI pieces) a multi-piece
// data set of them.
struct VtmBlock {
  std::string name;
  std::vector<std::string> files;  // relative to the .vtm
};
void write_vtm(const std::string& path, const std::vector<VtmBlock>& blocks);

}  // namespace bbm::compare

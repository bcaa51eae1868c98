#include "compare/vtm.h"

#include <sstream>

#include "cases/files.h"

namespace bbm::compare {

void write_vtm(const std::string& path, const std::vector<VtmBlock>& blocks) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\"?>\n"
       "<VTKFile type=\"vtkMultiBlockDataSet\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
       "  <vtkMultiBlockDataSet>\n";
  for (size_t k = 0; k < blocks.size(); ++k) {
    const VtmBlock& b = blocks[k];
    if (b.files.size() == 1) {
      x << "    <DataSet index=\"" << k << "\" name=\"" << b.name << "\" file=\"" << b.files[0]
        << "\"/>\n";
      continue;
    }
    x << "    <Piece index=\"" << k << "\" name=\"" << b.name << "\">\n";
    for (size_t q = 0; q < b.files.size(); ++q)
      x << "      <DataSet index=\"" << q << "\" file=\"" << b.files[q] << "\"/>\n";
    x << "    </Piece>\n";
  }
  x << "  </vtkMultiBlockDataSet>\n</VTKFile>\n";
  write_atomically(path, [&](std::ostream& o) { o << x.str(); });
}

}  // namespace bbm::compare

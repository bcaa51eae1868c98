// The windows the comparison coarse-grains the DEM's stress over (dem/README.md, "Windows"), and
// which window stands for each particle: shared by compare/ (compare/fields.cc, the report's
// numbers) and the DEM's VTK files (dem/vtk_output.cc), so the files hold the numbers the report
// compares.
#pragma once

#include <array>
#include <vector>

#include "dem/model.h"

namespace bbm::dem {

// Two primitive cells each way (primitive_cell), centred on each disc of the largest radius:
// the smallest box centred on a disc whose part inside the body is still a union of whole cells
// at an edge and a corner (dem/README.md, "Windows").
std::vector<Window> comparison_windows(const Model& m);

// Per particle, the window that stands for it: its own when it is a window's centre, else that
// of its nearest bonded neighbour which is one (the centre disc of mesh 2 lies inside the
// windows of its four corner discs; ties go to the lowest window index); -1 when none is.
std::vector<int> particle_windows(const Model& m, const std::vector<Window>& windows);

}  // namespace bbm::dem

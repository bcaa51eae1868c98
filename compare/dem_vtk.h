// The DEM's files of a comparison (dem/vtk_output.h): the .vtp of its final state, written here
// rather than by the DEM run, because what the report compares is known only here: the window
// stress (compare/fields.h) and, with the FEM, the FEM asked the same questions at the same
// particles; and the supports' .vtp beside it.
#pragma once

#include <string>
#include <vector>

#include "compare/fields.h"
#include "dem/run.h"

namespace bbm::compare {

// How far the bundle (.vtm) moves the DEM's blocks from the FEM's: up by this times the body's
// height, so that opening the .vtm shows them one above the other (FieldData offset_m).
constexpr double kDemOffsetHeights = 1.2;

struct DemVtkInput {
  const Scene& scene;
  const dem::DemRun& run;
  const WindowedDem& windows;
  const FemFields* fem = nullptr;         // the FEM's window averages on the finest level
  const fem::Sampler* sampler = nullptr;  // the finest level, for the displacements
  bool offset = false;                    // moved by kDemOffsetHeights (the bundle's)
};

// Writes <dir>/<stem>.vtp and <dir>/supports_<case>.vtp (stem "dem_<case>[_lambda<l>]", whose
// "dem_" becomes "supports_"); returns their paths, or nothing when the run has no finite state.
std::vector<std::string> write_dem_vtk(const DemVtkInput& in, const std::string& dir,
                                       const std::string& stem);

// The stem of a DEM run's files (DemRunOptions::vtk_prefix, else "dem_<case>").
std::string dem_stem(const Scene& s, const dem::DemRunOptions& o);

}  // namespace bbm::compare

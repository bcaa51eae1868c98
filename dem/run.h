// One DEM run of a scene, static or explicit as the scene says, with optional VTK frames.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "dem/explicit.h"
#include "dem/model.h"

namespace bbm::dem {

struct DemRunOptions {
  int threads = 1;
  std::string vtk_dir;      // empty: no VTK; else <vtk_dir>/<prefix>.vtp (final state)
  std::string vtk_prefix;   // file name stem, e.g. "dem_fixed_beam"
  long frame_every = 0;     // explicit: also a frame every N steps, and <prefix>.pvd over time
  std::function<void(long step, double residual)> progress;  // explicit: at each check
};

struct DemRun {
  Model model;
  Result result;
  std::optional<ExplicitRun> explicit_details;  // set for dem.solver = "explicit"
  std::vector<std::string> files;               // VTK files written
};

DemRun run_dem(const Scene& scene, double lambda, const DemRunOptions& o = {});

}  // namespace bbm::dem

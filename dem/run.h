// One DEM run of a scene, static or explicit as the scene says, with optional VTK frames.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "cases/verdict.h"
#include "dem/explicit.h"
#include "dem/model.h"

namespace bbm::dem {

struct DemRunOptions {
  int threads = 1;
  std::string vtk_dir;      // empty: no VTK; else <vtk_dir>/<prefix>.vtp (final state)
  std::string vtk_prefix;   // file name stem, e.g. "dem_fixed_beam"
  // False: the caller writes the final state's .vtp itself (compare/ does, with the window
  // stress it computes anyway and the FEM's values: compare/dem_vtk.h); frames are written here.
  bool final_vtp = true;
  // Explicit: also a frame every N steps, from the state at rest (t = 0) to the last step, and
  // <prefix>.pvd over them.
  long frame_every = 0;
  std::function<void(long step, double residual)> progress;  // explicit: at each check
};

struct DemRun {
  Model model;
  Result result;
  std::optional<ExplicitRun> explicit_details;  // set for dem.solver = "explicit"
  std::vector<std::string> files;               // VTK files written
  // Verdicts of the DEM's answers as answers of the discrete model (cases/verdict.h):
  // `displacement` for displacements (error in m), `force` for stresses and resultants.
  // Static: exact (a direct solve; backward_error is its relative residual), or converged (the
  // iterative solve: forces within the bars energy_error gives). Explicit: the
  // displacement converged within ExplicitRun::translation_error, forces within the bars its
  // energy_error gives; a run stopped short or unstable: not_converged with the reason.
  Verdict displacement, force;
  double backward_error = NAN;
  // Static: the relative change |dx| / |x| (infinity norms) of the refinement step (model.h,
  // StaticSolveInfo): the first solve's error to first order, so a bound on the refined one's.
  double refinement_change = NAN;
  // An iterative static solve or a converged explicit run: its bound on ||u - u*||_K [J^1/2]
  // (StaticSolveInfo::energy_norm_error, ExplicitRun::energy_error), from which compare/bars.h
  // derives each force and stress metric's bar (dem/force_bounds.h). NaN otherwise.
  double energy_error = NAN;
  std::string failure;  // a failed explicit run: one line (case, residual, steps, what to do)
  std::vector<std::string> warnings;  // where the DEM is out of its depth (dem/diagnostics.h)
  bool failed() const { return !failure.empty(); }
};

// |f - K u| / |f| over the free DOFs (the backward error of a static solve).
double backward_error(const Model& m, const Eigen::VectorXd& u);

DemRun run_dem(const Scene& scene, double lambda, const DemRunOptions& o = {});

// What --frame-every N would write for an explicit scene, before anything runs: the step count
// the spectrum predicts (the heavy-ball rate of the chosen alpha and dt: residual factor
// sqrt(1 - alpha dt) per step, so about 2 ln(tol) / ln(1 - alpha dt) steps, at most
// dem.max_steps), the frames (t = 0, every N steps, the last) and their bytes.
struct FrameEstimate {
  double steps = 0, frames = 0, bytes = 0;
};
FrameEstimate estimate_frames(const Scene& scene, double lambda, long frame_every);

}  // namespace bbm::dem

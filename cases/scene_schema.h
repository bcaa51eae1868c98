// The schema's words: for each key whose value is one of a few names, those names and what each
// stands for, in the order an error lists them ("expected one of: ..."). The names a scene's
// values print back as (edge_name, packing_name, ...: cases/scene.h) are defined beside them, in
// cases/scene_schema.cc. Internal to the scene's loading, like cases/scene_reader.h.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cases/scene.h"

namespace bbm::scene_detail {

// The names a key may take and the value each stands for (TableReader::choice).
template <typename T>
using Choices = std::vector<std::pair<const char*, T>>;

const Choices<int>& shape_choices();                               // geometry.shape
const Choices<SupportKind>& support_choices();                     // supports.<edge>
const Choices<Packing>& packing_choices();                         // dem.packing
const Choices<CalibrationPolicy>& calibration_choices();           // dem.calibration
const Choices<DemSolver>& dem_solver_choices();                    // dem.solver
const Choices<DemStaticSolver>& dem_static_solver_choices();       // dem.static_solver
const Choices<DemIntegrator>& dem_integrator_choices();            // dem.integrator
const Choices<std::string>& fem_solver_choices();                  // fem.solver
const Choices<bool>& fem_plane_choices();                          // fem.plane: plane strain?
const Choices<AnalyticKind>& analytic_choices();                   // analytic
const Choices<std::string>& gate_on_choices();                     // gates[k].on
const Choices<GateKind>& gate_kind_choices();                      // gates[k].kind

}  // namespace bbm::scene_detail

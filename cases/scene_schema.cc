// The schema's words (cases/scene_schema.h): the names each choice key may take, and the names
// a scene's values print back as (cases/scene.h).
#include "cases/scene_schema.h"

namespace bbm {

const char* edge_name(Edge e) {
  switch (e) {
    case Edge::left: return "left";
    case Edge::right: return "right";
    case Edge::bottom: return "bottom";
    case Edge::top: return "top";
  }
  return "?";
}

const char* support_name(SupportKind s) {
  switch (s) {
    case SupportKind::none: return "free";
    case SupportKind::fixed: return "fixed";
    case SupportKind::pinned: return "pinned";
    case SupportKind::roller_x: return "roller_x";
    case SupportKind::roller_y: return "roller_y";
  }
  return "?";
}

const char* calibration_name(CalibrationPolicy c) {
  switch (c) {
    case CalibrationPolicy::paper: return "paper";
    case CalibrationPolicy::column: return "column";
    case CalibrationPolicy::lattice: return "lattice";
    case CalibrationPolicy::section: return "section";
  }
  return "?";
}

const char* packing_name(Packing p) {
  switch (p) {
    case Packing::square: return "square";
    case Packing::square_centered: return "square_centered";
    case Packing::hexagonal: return "hexagonal";
  }
  return "?";
}

const char* dem_solver_name(DemSolver s) {
  return s == DemSolver::static_solve ? "static" : "explicit";
}

const char* dem_static_solver_name(DemStaticSolver s) {
  switch (s) {
    case DemStaticSolver::direct: return "direct";
    case DemStaticSolver::amg: return "amg";
    case DemStaticSolver::automatic: return "auto";
  }
  return "?";
}

namespace scene_detail {

// Each table is built on first use (a function's static), so none depends on the order in which
// the program's globals are initialised.

const Choices<int>& shape_choices() {
  static const Choices<int> c{{"rectangle", 0}};
  return c;
}

const Choices<SupportKind>& support_choices() {
  static const Choices<SupportKind> c{{"free", SupportKind::none},
                                      {"fixed", SupportKind::fixed},
                                      {"pinned", SupportKind::pinned},
                                      {"roller_x", SupportKind::roller_x},
                                      {"roller_y", SupportKind::roller_y}};
  return c;
}

const Choices<Packing>& packing_choices() {
  static const Choices<Packing> c{{"square", Packing::square},
                                  {"square_centered", Packing::square_centered},
                                  {"hexagonal", Packing::hexagonal}};
  return c;
}

const Choices<CalibrationPolicy>& calibration_choices() {
  static const Choices<CalibrationPolicy> c{{"paper", CalibrationPolicy::paper},
                                            {"column", CalibrationPolicy::column},
                                            {"lattice", CalibrationPolicy::lattice},
                                            {"section", CalibrationPolicy::section}};
  return c;
}

const Choices<DemSolver>& dem_solver_choices() {
  static const Choices<DemSolver> c{{"static", DemSolver::static_solve},
                                    {"explicit", DemSolver::explicit_dynamics}};
  return c;
}

const Choices<DemStaticSolver>& dem_static_solver_choices() {
  static const Choices<DemStaticSolver> c{{"auto", DemStaticSolver::automatic},
                                          {"direct", DemStaticSolver::direct},
                                          {"amg", DemStaticSolver::amg}};
  return c;
}

const Choices<DemIntegrator>& dem_integrator_choices() {
  static const Choices<DemIntegrator> c{{"central_difference", DemIntegrator::central_difference},
                                        {"printed", DemIntegrator::printed}};
  return c;
}

const Choices<std::string>& fem_solver_choices() {
  static const Choices<std::string> c{{"cholmod", "cholmod"}, {"umfpack", "umfpack"}};
  return c;
}

const Choices<bool>& fem_plane_choices() {
  static const Choices<bool> c{{"stress", false}, {"strain", true}};
  return c;
}

const Choices<AnalyticKind>& analytic_choices() {
  static const Choices<AnalyticKind> c{{"none", AnalyticKind::none},
                                       {"axial", AnalyticKind::axial},
                                       {"fixed_beam_uniform", AnalyticKind::fixed_beam_uniform},
                                       {"cantilever_end_load", AnalyticKind::cantilever_end_load},
                                       {"simply_supported", AnalyticKind::simply_supported}};
  return c;
}

const Choices<std::string>& gate_on_choices() {
  static const Choices<std::string> c{{"ratio", "ratio"},
                                      {"analytic_ratio", "analytic_ratio"},
                                      {"fem_analytic_ratio", "fem_analytic_ratio"},
                                      {"value", "value"}};
  return c;
}

const Choices<GateKind>& gate_kind_choices() {
  static const Choices<GateKind> c{{"derived", GateKind::derived},
                                   {"regression", GateKind::regression}};
  return c;
}

}  // namespace scene_detail

}  // namespace bbm

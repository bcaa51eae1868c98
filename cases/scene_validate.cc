// Checks across a scene's tables, and the warnings on keys that nothing uses
// (cases/scene_phases.h). Each runs after the tables it needs have been read, at the point of
// parse_scene where it always ran, so the first error a scene has is still the one reported.
#include <algorithm>
#include <cmath>

#include "cases/analytic.h"
#include "cases/scene_phases.h"
#include "cases/scene_schema.h"
#include "cases/supports.h"

namespace bbm::scene_detail {

namespace {

// A reader of the top-level table `key`, already read by its phase (which checked that it is
// a table): to point an error at one of its keys as that phase's reader would.
TableReader reader_of(const SceneInput& in, const std::string& key) {
  return TableReader(*in.doc.get(key)->as_table(), key, in.ctx);
}

// Keys a scene gives that its solver, policy or packing does not use: said, not refused (they
// are valid, and a --set may switch the solver back), one warning each naming what uses them.
void unused_dem_keys(Scene& s, const TableReader& d) {
  auto warn = [&](const std::string& key, const std::string& why) {
    s.warnings.push_back("dem." + key + ": " + why);
  };
  if (s.dem.solver == DemSolver::static_solve)
    for (const char* k : {"dt", "dt_factor", "alpha", "beta", "damping_ratio", "residual_tol",
                          "max_steps", "integrator"})
      if (d.has(k))
        warn(k, "not used by the static solve (dem.solver = \"static\"); the explicit solver "
                "(dem.solver = \"explicit\") uses it");
  if (s.dem.solver == DemSolver::explicit_dynamics && d.has("static_solver"))
    warn("static_solver", "not used by dem.solver = \"explicit\"; the static solve uses it");
  if (s.dem.packing != Packing::square_centered && d.has("small_radius"))
    warn("small_radius", std::string("not used by dem.packing = \"") +
                             packing_name(s.dem.packing) +
                             "\"; the square_centered packing's centre discs use it");
  const CalibrationPolicy c = s.dem.calibration;
  if ((c == CalibrationPolicy::lattice || c == CalibrationPolicy::section) && d.has("lambda") &&
      std::isfinite(s.dem.lambdas.front()))
    warn("lambda", std::string("superseded by dem.calibration = \"") + calibration_name(c) +
                       "\", which chooses lambda itself; dem.calibration = \"paper\" uses it");
}

}  // namespace

void check_supports_hold(const SceneInput& in, const Scene& s) {
  const std::string modes = unrestrained_modes(s);
  if (!modes.empty())
    in.ctx.fail("supports", "the supports leave a mechanism (free rigid-body " + modes + ")",
                in.doc.get("supports"));
}

void check_some_load(const SceneInput& in, const Scene& s) {
  bool any = false;
  for (Edge e : kAllEdges) {
    const EdgeLoad& load = s.load(e);
    if (load.present && (load.line_load.x != 0.0 || load.line_load.y != 0.0)) any = true;
  }
  for (const PatchLoad& p : s.patches)
    if (p.line_load.x != 0.0 || p.line_load.y != 0.0) any = true;
  if (!any) in.ctx.fail("loads", "no edge carries a non-zero load", in.doc.get("loads"));
}

void warn_unused_dem_keys(const SceneInput& in, Scene& s) {
  unused_dem_keys(s, reader_of(in, "dem"));
}

void check_dem_solver_takes_bearings(const SceneInput& in, const Scene& s) {
  const TableReader d = reader_of(in, "dem");
  // The explicit solver holds DOFs, it does not tie them: a rotating plate ties the particles
  // on it to the plate's rotation (dem/supports.cc), which only the static solve takes.
  if (s.dem.solver == DemSolver::explicit_dynamics)
    for (size_t k = 0; k < s.bearings.size(); ++k)
      if (!s.bearings[k].point() && s.bearings[k].holds != SupportKind::fixed)
        d.fail("solver", "explicit dynamics cannot take the rotating bearing plate "
                         "supports.bearing[" + std::to_string(k) + "] (use \"static\", a "
                         "point support or a fixed plate)");
  // The iterative solve takes held DOFs only (dem/static_amg.h): a rotating plate's ties
  // would make its matrix T^T K T, with other blocks than the particles' 3 x 3.
  if (s.dem.static_solver == DemStaticSolver::amg)
    for (size_t k = 0; k < s.bearings.size(); ++k)
      if (!s.bearings[k].point() && s.bearings[k].holds != SupportKind::fixed)
        d.fail("static_solver", "\"amg\" cannot take the rotating bearing plate "
                                "supports.bearing[" + std::to_string(k) + "] (use \"direct\")");
}

void check_particle_budget(const SceneInput& in, const Scene& s) {
  // Refuse a packing beyond the budget before anything is allocated.
  const double est = estimated_particles(s);
  if (est > static_cast<double>(s.dem.max_particles))
    reader_of(in, "dem").fail(
        "spacing", "would make about " + fmt(est) + " particles, more than dem.max_particles = " +
                       std::to_string(s.dem.max_particles) + " (raise the budget or the spacing)");
}

void check_stiffness_plane(const SceneInput& in, const Scene& s) {
  if (s.material.stiffness && s.fem.plane_strain)
    in.ctx.fail("material.stiffness",
                "is the plane-stress stiffness; fem.plane = \"strain\" needs the 3D constants",
                in.doc.get("material")->as_table()->get("stiffness"));
}

void check_fem_first_level(const SceneInput& in, const Scene& s) {
  // The FEM's first level must fit the budget (checked with the defaults too).
  const double first = fem_dofs_at(s, s.fem.degree, s.fem.first_level);
  if (first > static_cast<double>(s.fem.max_dofs))
    in.ctx.fail("fem.max_dofs", "the first FEM level would have about " + fmt(first) +
                                    " DOFs, more than the budget " + std::to_string(s.fem.max_dofs) +
                                    " (a very slender body or a high fem.first_level)");
}

void check_analytic(const SceneInput& in, const Scene& s) {
  if (s.material.stiffness && s.analytic != AnalyticKind::none)
    in.ctx.fail("analytic",
                "the closed form is the isotropic material's (E, nu), not material.stiffness's",
                in.doc.get("analytic"));
  if (const std::string why = analytic_contradiction(s); !why.empty())
    in.ctx.fail("analytic", why, in.doc.get("analytic"));
}

void check_memory_budget(const SceneInput& in, Scene& s) {
  // Memory budget, before anything is allocated. The DEM must fit whole; the FEM study stops
  // before a level that would not fit (as for fem.max_dofs), but its first must fit.
  const double budget = static_cast<double>(s.max_memory_mib);
  const double particles = estimated_particles(s);
  const double dem_mib =
      MemoryModel::dem_mib(particles, s.dem.solver == DemSolver::explicit_dynamics);
  if (dem_mib > budget)
    in.ctx.fail("max_memory_mib", "the DEM would need about " + fmt(dem_mib) + " MiB (about " +
                                      fmt(particles) + " particles), more than the budget " +
                                      std::to_string(s.max_memory_mib) +
                                      " MiB (raise the budget or dem.spacing)");
  const double per_dof = MemoryModel::per_dof_kib(s.fem.degree, s.fem.solver) / 1024.0;
  const double fit = (budget - MemoryModel::base_mib) / per_dof;
  const double first = fem_dofs_at(s, s.fem.degree, s.fem.first_level);
  if (s.compare.run_fem && first > fit)
    in.ctx.fail("max_memory_mib",
                "the first FEM level would need about " + fmt(MemoryModel::fem_mib(s.fem, first)) +
                    " MiB (" + fmt(first) + " DOFs), more than the budget " +
                    std::to_string(s.max_memory_mib) + " MiB (raise it or lower fem.first_level)");
  s.fem.memory_max_dofs = static_cast<long>(std::clamp(fit, 1.0, 1e15));
}

}  // namespace bbm::scene_detail

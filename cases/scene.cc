// Scene loading and validation (schema: cases/README.md).
//
// Every key is read through a TableReader that records which keys it used, so whatever is left
// over is an unknown key and an error. Every error names the file (with the line where the
// value stands, when toml++ knows it), the dotted key and the reason.
#include "scene.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <unistd.h>

#include "cases/analytic.h"
#include "cases/beam_statics.h"
#include "cases/scene_limits.h"
#include "cases/scene_reader.h"
#include "cases/scene_schema.h"
#include "cases/supports.h"

namespace bbm {

double estimated_particles(const Scene& s) {
  // (W/s + 1)(H/s + 1) discs, about twice that with the centre discs, 2/sqrt(3) times that in
  // hexagonal rows.
  return (s.geometry.width / s.dem.spacing + 1) * (s.geometry.height / s.dem.spacing + 1) *
         (s.dem.packing == Packing::square_centered ? 2.0 : 1.0) *
         (s.dem.packing == Packing::hexagonal ? 2.0 / std::sqrt(3.0) : 1.0);
}

long MemoryModel::default_budget_mib() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 16L * 1024;  // unknown: assume a 20 GiB machine
  return static_cast<long>(0.8 * static_cast<double>(pages) * static_cast<double>(page) /
                           (1024.0 * 1024.0));
}

double FemSettings::dofs_at(const Geometry& g, int degree, int level) {
  const double h = std::min(g.width, g.height);
  const double nx = std::max(1.0, std::round(g.width / h)) * std::pow(2.0, level);
  const double ny = std::max(1.0, std::round(g.height / h)) * std::pow(2.0, level);
  return 2.0 * (degree * nx + 1) * (degree * ny + 1);
}

Vec2 Scene::total_load() const {
  Vec2 f;
  for (Edge e : kAllEdges) {
    const EdgeLoad& l = load(e);
    if (!l.present) continue;
    f.x += l.line_load.x * geometry.edge_length(e);
    f.y += l.line_load.y * geometry.edge_length(e);
  }
  for (const PatchLoad& p : patches) {
    f.x += p.line_load.x * p.width;
    f.y += p.line_load.y * p.width;
  }
  return f;
}

using namespace scene_detail;

Override parse_override(const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set", assignment, "expected key=value");
  return {assignment.substr(0, eq), assignment.substr(eq + 1)};
}

namespace {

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

Scene parse_scene(const std::string& text, const std::string& file,
                  const std::vector<Override>& overrides) {
  check_scene_text(text, file);  // before the parser recurses (cases/scene_limits.h)
  for (const Override& o : overrides) check_override_key(o.key);
  toml::table doc;
  try {
    doc = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    std::string where = file;
    if (e.source().begin.line > 0) where += ":" + std::to_string(e.source().begin.line);
    throw InputError(where, "", "not valid TOML: " + std::string(e.description()));
  }
  Context ctx{file, {}};
  for (const Override& o : overrides) {
    apply_override(doc, o);
    ctx.overridden.insert(o.key);
  }

  Scene s;
  s.file = file;
  TableReader root(doc, "", ctx);
  {
    std::string stem = file;
    if (auto p = stem.find_last_of('/'); p != std::string::npos) stem = stem.substr(p + 1);
    if (auto p = stem.rfind(".toml"); p != std::string::npos) stem = stem.substr(0, p);
    s.name = root.string("name", stem);
    if (const std::string why = scene_name_problem(s.name); !why.empty())
      root.fail("name", quoted(s.name.substr(0, 120)) +
                            (root.has("name") ? "" : " (the file's name, as no name is given)") +
                            " is not a scene name: it " + why +
                            " (a name is letters, digits, '_', '-' and '.', not leading '.', at "
                            "most 100 characters: it names the output folder and files)");
    s.description = root.string("description", std::string());
    s.family = root.string("family", std::string());
    s.max_memory_mib =
        root.integer("max_memory_mib", MemoryModel::default_budget_mib(), 64, 1L << 40);
  }

  {  // [geometry]
    TableReader g(root.table("geometry"), "geometry", ctx);
    g.choice<int>("shape", 0, shape_choices());
    s.geometry.width = g.number("width", std::nullopt, positive, "> 0 [m]");
    s.geometry.height = g.number("height", std::nullopt, positive, "> 0 [m]");
    s.geometry.thickness = g.number("thickness", std::nullopt, positive, "> 0 [m]");
    g.finish();
  }

  {  // [material]
    TableReader m(root.table("material"), "material", ctx);
    s.material.young = m.number("young", std::nullopt, positive, "> 0 [Pa]");
    s.material.poisson = m.number(
        "poisson", std::nullopt, [](double v) { return v > -1.0 && v < 0.5; },
        "in (-1, 0.5)");
    s.material.density = m.number("density", 2500.0, positive, "> 0 [kg/m^3]");
    s.material.tensile_strength = m.optional_number("tensile_strength", positive, "> 0 [Pa]");
    s.material.compressive_strength =
        m.optional_number("compressive_strength", positive, "> 0 [Pa]");
    s.material.shear_strength = m.optional_number("shear_strength", positive, "> 0 [Pa]");
    if (m.has("stiffness")) {
      const toml::node* n = m.get("stiffness");
      const std::vector<double> c = m.numbers("stiffness", *n, 4, nullptr, "");
      // Positive definite (the strain energy e^T C e > 0 for every e != 0): C66 > 0 for the
      // shear block, and the 2 x 2 normal block's leading minor C11 and determinant
      // C11 C22 - C12^2 (Sylvester's criterion; C22 > 0 follows).
      if (!(c[0] > 0 && c[3] > 0 && c[0] * c[2] - c[1] * c[1] > 0))
        m.fail("stiffness",
               "[C11, C12, C22, C66] must be positive definite (C11 > 0, C66 > 0, "
               "C11 C22 > C12^2; got [" + fmt(c[0]) + ", " + fmt(c[1]) + ", " + fmt(c[2]) +
                   ", " + fmt(c[3]) + "])",
               n);
      s.material.stiffness = std::array<double, 4>{c[0], c[1], c[2], c[3]};
    }
    m.finish();
  }

  {  // [supports]
    TableReader sup(root.table("supports"), "supports", ctx);
    for (Edge e : kAllEdges)
      s.supports[static_cast<int>(e)] =
          sup.choice<SupportKind>(edge_name(e), SupportKind::none, support_choices());
    read_bearings(sup, ctx, s);
    sup.finish();
    const std::string modes = unrestrained_modes(s);
    if (!modes.empty())
      ctx.fail("supports", "the supports leave a mechanism (free rigid-body " + modes + ")",
               doc.get("supports"));
  }

  {  // [loads.<edge>]
    TableReader loads(root.table("loads"), "loads", ctx);
    bool any = false;
    for (Edge e : kAllEdges) {
      const toml::table* t = loads.optional_table(edge_name(e));
      if (!t) continue;
      TableReader l(*t, std::string("loads.") + edge_name(e), ctx);
      EdgeLoad& load = s.loads[static_cast<int>(e)];
      const bool line = l.has("line_load"), total = l.has("total_force");
      if (line == total)
        l.fail(line ? "total_force" : "line_load",
               "give exactly one of line_load [N/m] and total_force [N]",
               line ? nullptr : static_cast<const toml::node*>(t));
      load.present = true;
      if (line) {
        load.line_load = l.vec2("line_load");
      } else {
        const Vec2 f = l.vec2("total_force");
        const double len = s.geometry.edge_length(e);
        load.line_load = {f.x / len, f.y / len};
        load.given_as_total = true;
      }
      l.finish();
      const SupportKind k = s.support(e);
      if (k == SupportKind::fixed || k == SupportKind::pinned)
        l.fail(line ? "line_load" : "total_force",
               std::string("the edge is ") + support_name(k) +
                   ": its load would go straight into the support");
      if (load.line_load.x != 0.0 || load.line_load.y != 0.0) any = true;
    }
    read_patches(loads, ctx, s);
    for (const PatchLoad& p : s.patches)
      if (p.line_load.x != 0.0 || p.line_load.y != 0.0) any = true;
    loads.finish();
    if (!any) ctx.fail("loads", "no edge carries a non-zero load", doc.get("loads"));
  }

  {  // [dem]
    TableReader d(root.table("dem"), "dem", ctx);
    s.dem.packing = d.choice<Packing>("packing", std::nullopt, packing_choices());
    const double min_side = std::min(s.geometry.width, s.geometry.height);
    s.dem.spacing = d.number("spacing", std::nullopt, positive, "> 0 [m]");
    if (s.dem.spacing > min_side)
      d.fail("spacing", "larger than the body (" + fmt(s.dem.spacing) + " m > shorter side " +
                            fmt(min_side) + " m): no two particles fit across it");
    s.dem.calibration =
        d.choice<CalibrationPolicy>("calibration", CalibrationPolicy::paper, calibration_choices());
    const toml::node* lam = d.get("lambda");
    const auto lam_ok = [](double v) { return v > 0.0 && v <= 2.0; };
    if (lam && lam->is_string()) {  // dem.lambda = "calibrate": the column policy
      if (lam->value<std::string>().value_or("") != "calibrate")
        d.fail("lambda", "a number, an array of numbers, or \"calibrate\" (got \"" +
                             lam->value<std::string>().value_or("") + "\")");
      if (d.has("calibration") && s.dem.calibration != CalibrationPolicy::column)
        d.fail("lambda", std::string("\"calibrate\" is the column policy, not dem.calibration = "
                                     "\"") + calibration_name(s.dem.calibration) + "\"");
      s.dem.calibration = CalibrationPolicy::column;
      lam = nullptr;
    } else if (s.dem.calibration == CalibrationPolicy::paper) {
      if (!lam) d.fail("lambda", "missing (a number, an array of numbers, each > 0, or \"calibrate\")");
    }
    // Under the column, lattice and section policies a dem.lambda of the file (the shipped
    // scenes carry the paper's) is superseded; the policy's note says so.
    if (lam && lam->is_array())
      s.dem.lambdas = d.numbers("lambda", *lam, 0, lam_ok, "in (0, 2]");
    else if (lam)
      s.dem.lambdas = {d.number_of("lambda", *lam, lam_ok, "in (0, 2]")};
    else
      s.dem.lambdas = {NAN};  // set by dem::resolve_calibration; build_model refuses NaN
    s.dem.bond_young = d.optional_number("bond_young", positive, "> 0 [Pa]");
    if (s.dem.bond_young && s.dem.calibration != CalibrationPolicy::paper)
      d.fail("bond_young", std::string("dem.calibration = \"") + calibration_name(s.dem.calibration) +
                               "\" chooses the bond modulus itself (or lambda with E_bond = E)");
    s.dem.solver = d.choice<DemSolver>("solver", DemSolver::static_solve, dem_solver_choices());
    s.dem.static_solver = d.choice<DemStaticSolver>("static_solver", DemStaticSolver::automatic,
                                                    dem_static_solver_choices());
    s.dem.bond_tolerance = d.number(
        "bond_tolerance", 0.02, [](double v) { return v >= 0.0 && v <= 0.2; }, "in [0, 0.2]");
    s.dem.small_radius = d.number(
        "small_radius", 0.4, [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)");
    s.dem.integrator = d.choice<DemIntegrator>("integrator", DemIntegrator::central_difference,
                                               dem_integrator_choices());
    s.dem.dt_factor = d.number(
        "dt_factor", 0.9, [](double v) { return v > 0.0 && v < 1.0; },
        "in (0, 1): a time step at or above the critical one is unstable");
    if (d.has("dt")) {
      if (d.has("dt_factor")) d.fail("dt", "give dem.dt [s] or dem.dt_factor, not both");
      s.dem.dt = d.number("dt", std::nullopt, positive, "> 0 [s]");
    }
    const auto non_negative = [](double v) { return v >= 0.0; };
    s.dem.alpha = d.optional_number("alpha", non_negative, ">= 0 [1/s]");
    s.dem.beta = d.optional_number("beta", non_negative, ">= 0 [s]");
    s.dem.damping_ratio = d.optional_number("damping_ratio", positive, "> 0");
    if (s.dem.alpha && s.dem.damping_ratio)
      d.fail("damping_ratio", "give dem.alpha or dem.damping_ratio, not both");
    s.dem.residual_tol = d.number(
        "residual_tol", 1e-6, [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)");
    s.dem.max_steps = d.integer("max_steps", s.dem.max_steps, 1, 1000000000L);
    s.dem.max_particles = d.integer("max_particles", s.dem.max_particles, 1, 100000000L);
    d.finish();
    unused_dem_keys(s, d);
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
    // Refuse a packing beyond the budget before anything is allocated.
    const double est = estimated_particles(s);
    if (est > static_cast<double>(s.dem.max_particles))
      d.fail("spacing", "would make about " + fmt(est) + " particles, more than dem.max_particles = " +
                            std::to_string(s.dem.max_particles) + " (raise the budget or the spacing)");
  }

  if (const toml::table* f = root.optional_table("fem")) {  // [fem]
    TableReader r(*f, "fem", ctx);
    if (r.has("degree") && f->get("degree")->is_string()) {
      if (r.string("degree", std::nullopt) != "auto")
        r.fail("degree", "expected an integer in [1, 4] or \"auto\"");
      s.fem.degree_auto = true;
      s.fem.degree = 2;
    } else {
      s.fem.degree = static_cast<int>(r.integer("degree", 2, 1, 4));
    }
    s.fem.refinements_given = r.has("refinements");
    s.fem.refinements = static_cast<int>(r.integer("refinements", 5, 0, FemSettings::kMaxLevel));
    s.fem.first_level =
        static_cast<int>(r.integer("first_level", 0, 0, FemSettings::kMaxLevel));
    if (s.fem.refinements_given && s.fem.first_level > s.fem.refinements)
      r.fail("first_level", "must not exceed fem.refinements");
    // Without fem.refinements the study waits for every metric up to level 5 or first_level.
    if (!s.fem.refinements_given) s.fem.refinements = std::max(5, s.fem.first_level);
    s.fem.adaptive = r.boolean("adaptive", false);
    s.fem.solver = r.choice<std::string>("solver", std::string("cholmod"), fem_solver_choices());
    if (r.has("converge_on")) s.fem.converge_on = r.strings("converge_on");
    s.fem.max_dofs = r.integer("max_dofs", s.fem.max_dofs, 100, 1000000000L);
    s.fem.tolerance = r.number(
        "tolerance", 1e-4, [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)");
    s.fem.plane_strain = r.choice<bool>("plane", false, fem_plane_choices());
    r.finish();
  }
  if (s.material.stiffness && s.fem.plane_strain)
    ctx.fail("material.stiffness",
             "is the plane-stress stiffness; fem.plane = \"strain\" needs the 3D constants",
             root.get("material") ? root.get("material")->as_table()->get("stiffness") : nullptr);
  {  // The FEM's first level must fit the budget (checked with the defaults too).
    const double first = fem_dofs_at(s, s.fem.degree, s.fem.first_level);
    if (first > static_cast<double>(s.fem.max_dofs))
      ctx.fail("fem.max_dofs", "the first FEM level would have about " + fmt(first) +
                                   " DOFs, more than the budget " + std::to_string(s.fem.max_dofs) +
                                   " (a very slender body or a high fem.first_level)");
  }

  s.analytic = root.choice<AnalyticKind>("analytic", AnalyticKind::none, analytic_choices());
  if (s.material.stiffness && s.analytic != AnalyticKind::none)
    ctx.fail("analytic",
             "the closed form is the isotropic material's (E, nu), not material.stiffness's",
             root.get("analytic"));
  if (const std::string why = analytic_contradiction(s); !why.empty())
    ctx.fail("analytic", why, root.get("analytic"));

  if (const toml::table* p = root.optional_table("paper")) {  // [paper]
    TableReader r(*p, "paper", ctx);
    PaperReference ref;
    ref.source = r.string("source", std::string());
    if (r.has("lambdas")) ref.lambdas = r.numbers("lambdas", *r.get("lambdas"), 0, positive, "> 0");
    if (r.has("dy_mm")) ref.dy_mm = r.numbers("dy_mm", *r.get("dy_mm"), 0, positive, "> 0");
    if (ref.lambdas.size() != ref.dy_mm.size())
      r.fail("dy_mm", "must have one entry per paper.lambdas entry");
    ref.fit_a = r.optional_number("fit_a", positive, "> 0");
    ref.fit_b = r.optional_number("fit_b");
    ref.fit_r2 = r.optional_number("fit_r2");
    ref.lambda_star = r.optional_number("lambda_star", positive, "> 0");
    ref.tolerance = r.number(
        "tolerance", 0.0, [](double v) { return v >= 0.0 && v < 1.0; }, "in [0, 1)");
    for (const char* side : {"fem", "dem"}) {
      const toml::table* t = r.optional_table(side);
      if (!t) continue;
      TableReader m(*t, std::string("paper.") + side, ctx);
      auto& out = std::string(side) == "fem" ? ref.fem : ref.dem;
      for (auto&& [k, v] : *t) {
        const std::string key(k.str());
        m.get(key);
        out[key] = m.number_of(key, v, nullptr, "");
      }
      m.finish();
    }
    r.finish();
    s.paper = ref;
  }

  if (root.has("gates")) {  // [[gates]]
    const toml::node* g = root.get("gates");
    const toml::array* arr = g->as_array();
    if (!arr || !arr->is_array_of_tables())
      ctx.fail("gates", "expected an array of tables ([[gates]] entries)", g);
    for (size_t k = 0; k < arr->size(); ++k) {
      TableReader r(*arr->get(k)->as_table(), "gates[" + std::to_string(k) + "]", ctx);
      Gate gate;
      gate.metric = r.string("metric", std::nullopt);
      gate.on = r.choice<std::string>("on", std::string("ratio"), gate_on_choices());
      if (!r.has("min") && !r.has("max")) r.fail("max", "missing (give min, max or both)");
      gate.min = r.number("min", -INFINITY);
      gate.max = r.number("max", INFINITY);
      if (gate.min > gate.max) r.fail("max", "must not be below min");
      gate.why = r.string("why", std::string());
      gate.kind = r.choice<GateKind>("kind", std::nullopt, gate_kind_choices());
      gate.measured_at = r.string("measured_at", std::string());
      if (gate.kind == GateKind::derived && gate.why.empty())
        r.fail("why", "a derived gate says where its bounds come from");
      if (gate.kind == GateKind::regression && gate.measured_at.empty())
        r.fail("measured_at", "missing: a regression band names the commit it was measured at");
      if (gate.kind == GateKind::derived && !gate.measured_at.empty())
        r.fail("measured_at", "only a regression band has one");
      r.finish();
      if ((gate.on == "analytic_ratio" || gate.on == "fem_analytic_ratio") &&
          s.analytic == AnalyticKind::none)
        r.fail("on", "the scene has no closed form (set analytic)");
      s.gates.push_back(gate);
    }
  }

  if (const toml::table* c = root.optional_table("compare")) {  // [compare]
    TableReader r(*c, "compare", ctx);
    s.compare.corner_exclusion = r.number(
        "corner_exclusion", 0.1, [](double v) { return v >= 0.0 && v < 0.5; }, "in [0, 0.5)");
    s.compare.run_fem = r.boolean("run_fem", true);
    if (r.has("metrics")) s.compare.metrics = r.strings("metrics");
    if (r.has("require")) s.compare.require = r.strings("require");
    // Deprecated: checked as before (bad input stays bad input), then ignored with a warning.
    if (const toml::node* a = r.get("allow_unconverged"); a && a->is_array())
      s.compare.allow_unconverged_metrics = r.strings("allow_unconverged");
    else if (a && !a->is_boolean())
      r.fail("allow_unconverged",
             std::string("expected true, false or an array of metric names, got ") +
                 type_name(*a),
             a);
    else
      r.boolean("allow_unconverged", false);
    if (r.has("allow_unconverged")) {
      s.compare.allow_unconverged_given = true;
      s.deprecations.push_back(
          "compare.allow_unconverged: deprecated, and it does nothing: a run now fails only on "
          "a gate it cannot judge or a required value (compared displacements and section "
          "resultants, compare.require) that is not certified; an uncertified stress extreme "
          "or window is reported with its reason and never fails the run. Remove the key (it "
          "goes in the next release)");
    }
    r.finish();
  }

  {  // Memory budget, before anything is allocated. The DEM must fit whole; the FEM study
     // stops before a level that would not fit (as for fem.max_dofs), but its first must fit.
    const double budget = static_cast<double>(s.max_memory_mib);
    const double particles = estimated_particles(s);
    const double dem_mib =
        MemoryModel::dem_mib(particles, s.dem.solver == DemSolver::explicit_dynamics);
    if (dem_mib > budget)
      ctx.fail("max_memory_mib", "the DEM would need about " + fmt(dem_mib) + " MiB (about " +
                                     fmt(particles) + " particles), more than the budget " +
                                     std::to_string(s.max_memory_mib) +
                                     " MiB (raise the budget or dem.spacing)");
    const double per_dof = MemoryModel::per_dof_kib(s.fem.degree, s.fem.solver) / 1024.0;
    const double fit = (budget - MemoryModel::base_mib) / per_dof;
    const double first = fem_dofs_at(s, s.fem.degree, s.fem.first_level);
    if (s.compare.run_fem && first > fit)
      ctx.fail("max_memory_mib",
               "the first FEM level would need about " + fmt(MemoryModel::fem_mib(s.fem, first)) +
                   " MiB (" + fmt(first) + " DOFs), more than the budget " +
                   std::to_string(s.max_memory_mib) + " MiB (raise it or lower fem.first_level)");
    s.fem.memory_max_dofs = static_cast<long>(std::clamp(fit, 1.0, 1e15));
  }
  root.finish();
  check_magnitudes(s, [&](const std::string& key, const std::string& why) { ctx.fail(key, why); });
  return s;
}

Scene load_scene(const std::string& path, const std::vector<Override>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "", "is a directory, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the scene file");
  // Read at most one byte past the limit: /dev/zero or a 100 MB file is refused, not slurped.
  std::string text(kMaxSceneBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw InputError(path, "", "cannot read the scene file (is it a directory?)");
  text.resize(static_cast<std::size_t>(in.gcount()));
  return parse_scene(text, path, overrides);
}

}  // namespace bbm

// Reading a scene's tables (cases/scene_phases.h): one phase per table, each reading its keys
// through a TableReader in the order they were always read (the first error is the one said),
// checking what the table alone can say, and ending with the table's unknown-key check.
#include <cmath>

#include "cases/scene_limits.h"
#include "cases/scene_phases.h"
#include "cases/scene_schema.h"
#include "cases/supports.h"

namespace bbm::scene_detail {

void read_identity(const SceneInput& in, Scene& s) {
  TableReader& root = in.root;
  std::string stem = s.file;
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

void read_geometry(const SceneInput& in, Scene& s) {
  TableReader g(in.root.table("geometry"), "geometry", in.ctx);
  g.choice<int>("shape", 0, shape_choices());
  s.geometry.width = g.number("width", std::nullopt, positive, "> 0 [m]");
  s.geometry.height = g.number("height", std::nullopt, positive, "> 0 [m]");
  s.geometry.thickness = g.number("thickness", std::nullopt, positive, "> 0 [m]");
  g.finish();
}

void read_material(const SceneInput& in, Scene& s) {
  TableReader m(in.root.table("material"), "material", in.ctx);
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

void read_supports(const SceneInput& in, Scene& s) {
  TableReader sup(in.root.table("supports"), "supports", in.ctx);
  for (Edge e : kAllEdges)
    s.supports[static_cast<int>(e)] =
        sup.choice<SupportKind>(edge_name(e), SupportKind::none, support_choices());
  read_bearings(sup, in.ctx, s);
  sup.finish();
}

void read_loads(const SceneInput& in, Scene& s) {
  TableReader loads(in.root.table("loads"), "loads", in.ctx);
  for (Edge e : kAllEdges) {
    const toml::table* t = loads.optional_table(edge_name(e));
    if (!t) continue;
    TableReader l(*t, std::string("loads.") + edge_name(e), in.ctx);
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
  }
  read_patches(loads, in.ctx, s);
  loads.finish();
}

namespace {

// What the packing and its bonds are: packing, spacing, the calibration policy and what it
// leaves to the scene (lambda, bond_young).
void read_dem_lattice(TableReader& d, Scene& s) {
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
}

// How the DEM is solved, and its budgets. bond_tolerance and small_radius (the lattice's) are
// read here, between the solvers and the integrator, as they always were: the order in which
// keys are read decides which of two errors is reported.
void read_dem_solver(TableReader& d, Scene& s) {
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
}

}  // namespace

void read_dem(const SceneInput& in, Scene& s) {
  TableReader d(in.root.table("dem"), "dem", in.ctx);
  read_dem_lattice(d, s);
  read_dem_solver(d, s);
  d.finish();
}

void read_fem(const SceneInput& in, Scene& s) {
  const toml::table* f = in.root.optional_table("fem");
  if (!f) return;
  TableReader r(*f, "fem", in.ctx);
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

void read_analytic(const SceneInput& in, Scene& s) {
  s.analytic = in.root.choice<AnalyticKind>("analytic", AnalyticKind::none, analytic_choices());
}

void read_paper(const SceneInput& in, Scene& s) {
  const toml::table* p = in.root.optional_table("paper");
  if (!p) return;
  TableReader r(*p, "paper", in.ctx);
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
    TableReader m(*t, std::string("paper.") + side, in.ctx);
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

namespace {

// One [[gates]] entry's keys (its table's unknown keys are read_gates' to check).
Gate read_gate(TableReader& r) {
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
  return gate;
}

}  // namespace

void read_gates(const SceneInput& in, Scene& s) {
  if (!in.root.has("gates")) return;
  const toml::node* g = in.root.get("gates");
  const toml::array* arr = g->as_array();
  if (!arr || !arr->is_array_of_tables())
    in.ctx.fail("gates", "expected an array of tables ([[gates]] entries)", g);
  for (size_t k = 0; k < arr->size(); ++k) {
    TableReader r(*arr->get(k)->as_table(), "gates[" + std::to_string(k) + "]", in.ctx);
    const Gate gate = read_gate(r);
    r.finish();
    // Against the scene's closed form (read before): checked entry by entry, before the next
    // entry is read.
    if ((gate.on == "analytic_ratio" || gate.on == "fem_analytic_ratio") &&
        s.analytic == AnalyticKind::none)
      r.fail("on", "the scene has no closed form (set analytic)");
    s.gates.push_back(gate);
  }
}

void read_compare(const SceneInput& in, Scene& s) {
  const toml::table* c = in.root.optional_table("compare");
  if (!c) return;
  TableReader r(*c, "compare", in.ctx);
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

}  // namespace bbm::scene_detail

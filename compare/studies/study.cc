// The study runner (compare/studies/study.h): the sweep. Output shapes are in study_report.cc.
#include "compare/studies/study.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "compare/compare.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "compare/studies/scaling.h"
#include "dem/run.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

namespace fs = std::filesystem;

namespace {

// Peak memory per point: Linux resets a process's peak resident set (VmHWM) to its current
// resident set when "5" is written to /proc/self/clear_refs; VmHWM read at the point's end is
// then the peak during the point. It is the whole process's: the libraries and the heap the
// allocator keeps from earlier points (dem/alloc_tuning.h) are in it, so it bounds what the
// point needs from above; MemoryModel's estimate is written beside it.
bool reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5";
  f.flush();
  return static_cast<bool>(f);
}
double read_peak_mib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return NAN;
}

Timing timing_of(const std::vector<double>& t) {
  Timing out;
  if (t.empty()) return out;
  out.repetitions = static_cast<int>(t.size());
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  out.min = *lo;
  out.max = *hi;
  out.median = median(t);
  return out;
}

std::string num(double v) {
  std::ostringstream o;
  o << std::setprecision(17) << v;
  return o.str();
}

// The scenes a target names: a scene file; or, in the cases folder, the scenes whose `family`
// is the target, or the one whose name or file stem is.
std::vector<std::string> resolve_target(const StudyOptions& o, std::string& dir_used) {
  std::error_code ec;
  if (fs::is_regular_file(o.target, ec)) return {o.target};
  dir_used = o.cases_dir.empty() ? default_cases_dir() : o.cases_dir;
  if (!fs::is_directory(dir_used, ec))
    throw InputError("--cases", dir_used, "not a folder of scene files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir_used))
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<std::string> family, named;
  for (const std::string& f : files) {
    const Scene s = load_scene(f);  // a bad scene in the folder stops the study (exit 2)
    if (s.family == o.target) family.push_back(f);
    if (s.name == o.target || fs::path(f).stem() == o.target) named.push_back(f);
  }
  if (!family.empty()) return family;
  if (!named.empty()) return {named.front()};
  throw InputError("study", o.target,
                   "no scene file, and no scene or family of that name in " + dir_used);
}

PointError error_of(const std::string& k, double value, double reference, const Verdict& rv,
                    const std::map<std::string, double>& closed) {
  PointError e;
  e.metric = k;
  e.value = value;
  e.reference = reference;
  e.reference_verdict = rv;
  e.signed_rel = value / reference - 1.0;
  if (rv.gateable() && std::isfinite(rv.error_estimate) && reference != 0.0)
    e.reference_rel = std::abs(rv.error_estimate / reference);
  const auto it = closed.find(k);
  if (it != closed.end() && it->second != 0.0) {
    e.closed_form = it->second;
    // The closed forms carry the sign convention of beam theory; compare magnitudes' ratio
    // with the sign of the value's own.
    e.closed_form_rel = std::abs(value / it->second) - 1.0;
  }
  return e;
}

struct Sweep {
  std::vector<int> rows;
  int max_level = 0;
  long explicit_particles = 0;  // explicit DEM only up to this many particles (bounded cost)
};

Sweep sweep_of(const Scene& s, bool quick) {
  Sweep w;
  w.rows = quick ? std::vector<int>{3, 6, 12} : std::vector<int>{3, 4, 6, 8, 12, 16, 24, 32, 40};
  w.max_level = quick ? std::min(s.fem.refinements, 3) : s.fem.refinements;
  // The explicit run costs about steps x bonds, and its steps grow with the rows across the
  // depth (the lowest mode's period over the highest's): a few thousand particles keep a run
  // well under a second on one core (README, "Performance").
  w.explicit_particles = quick ? 800 : 5000;
  return w;
}

// Singular in particle size, as `verify` judges a family (compare/studies/family.h): along one
// packing's three finest sizes, a metric whose reference (the FEM asked at that size's windows) grows
// in magnitude at every step as the discs shrink, with changes that do not shrink (observed
// order <= 0.3 over the last two), compares a quantity that has no limit: its errors keep their
// values but lose the reference's bar (singular), so no threshold is reached on it.
void flag_singular_in_particle_size(SceneStudy& st) {
  for (const std::string& pk : {"square", "square_centered", "hexagonal"})
    for (const std::string& k : st.metrics) {
      std::vector<std::pair<double, PointError*>> series;  // (spacing, error), spacing falling
      for (StudyPoint& p : st.points)
        if (p.method == "dem" && p.packing == pk && p.status == "ok")
          for (PointError& e : p.errors)
            if (e.metric == k) series.push_back({p.spacing, &e});
      std::vector<std::pair<double, double>> ref;  // one value per size (any solver, lambda)
      for (const auto& [sp, e] : series)
        if (ref.empty() || std::abs(ref.back().first - sp) > 1e-12 * sp)
          ref.push_back({sp, e->reference});
      std::sort(ref.begin(), ref.end(), [](auto a, auto b) { return a.first > b.first; });
      ref.erase(std::unique(ref.begin(), ref.end(),
                            [](auto a, auto b) { return std::abs(a.first - b.first) < 1e-12; }),
                ref.end());
      // The three finest sizes, as verify judges a family of three (the coarsest sizes' windows
      // are as large as the depth and say nothing about the limit).
      if (ref.size() > 3) ref.erase(ref.begin(), ref.end() - 3);
      const size_t n = ref.size();
      if (n < 3) continue;
      bool growing = true;
      for (size_t i = 1; i < n; ++i)
        growing &= std::abs(ref[i].second) > std::abs(ref[i - 1].second);
      const double d1 = ref[n - 2].second - ref[n - 3].second;
      const double d2 = ref[n - 1].second - ref[n - 2].second;
      const double order =
          std::log(std::abs(d1) / std::abs(d2)) / std::log(ref[n - 2].first / ref[n - 1].first);
      if (!(growing && !(order > 0.3))) continue;
      std::ostringstream why;
      why << "singular in particle size (" << pk << ": the reference grows as the discs shrink, "
          << "order " << std::setprecision(2) << order << ")";
      for (auto& [sp, e] : series) {
        e->reference_verdict = Verdict::with_reason(Status::singular, why.str());
        e->reference_rel = NAN;
      }
    }
}

// The reference: the scene's converged FEM study, at the scene's own particles.
CaseComparison reference_of(const Scene& base, const StudyOptions& o, SceneStudy& st) {
  CompareOptions ro;
  ro.fem_cache_dir = o.fem_cache_dir;
  CaseComparison ref = compare_case(base, base.dem.lambda(), ro);
  if (!ref.has_fem) throw InputError(base.file, "compare.run_fem", "a study needs the FEM");
  std::ostringstream l;
  l << "FEM Q" << base.fem.degree << ", " << ref.fem.levels.size() << " levels to level "
    << ref.fem.finest.level << ", " << ref.fem.finest.dofs << " DOFs"
    << (ref.fem.reached_tolerance ? ", fem.tolerance reached" : ", fem.tolerance NOT reached");
  st.reference_label = l.str();
  for (const std::string& k : st.metrics)
    if (ref.fem.metrics.count(k) && ref.fem_verdicts.count(k)) {
      const double v = ref.fem.metrics.at(k).value;
      st.reference.push_back(error_of(k, v, v, ref.fem_verdicts.at(k), ref.analytic));
    }
  return ref;
}

// What a point is swept over, beside the scene file and the study's options.
struct PointAt {
  const std::string& file;
  const Scene& base;
  const Sweep& sweep;
  const StudyOptions& o;
  const std::function<void(const std::string&)>& say;
};

// The timed repetitions of a DEM point (after its first run, which warmed the caches).
void time_dem_point(const Scene& s, double lambda, int repetitions, StudyPoint& p) {
  std::vector<double> t, spec, integ;
  const bool peak_ok = reset_peak();
  for (int r = 0; r < repetitions; ++r) {
    const dem::DemRun d = dem::run_dem(s, lambda);
    t.push_back(d.result.wall_s);
    if (d.explicit_details) {
      spec.push_back(d.explicit_details->spectrum.wall_s);
      integ.push_back(d.explicit_details->stats.wall_s);
      p.steps = d.explicit_details->stats.steps;
    }
  }
  p.peak_rss_mib = peak_ok ? read_peak_mib() : NAN;
  p.wall = timing_of(t);
  if (!spec.empty()) {
    p.spectrum_s = median(spec);
    p.integration_s = median(integ);
  }
}

// One DEM point: a packing, a size, a solver and a lambda, against the FEM asked at its places.
StudyPoint dem_point(const PointAt& at, Packing pk, int rows, DemSolver solver, double lambda,
                     const std::vector<std::string>& metrics) {
  StudyPoint p;
  p.method = "dem";
  p.packing = packing_name(pk);
  p.solver = dem_solver_name(solver);
  p.rows = rows;
  p.spacing = at.base.geometry.height / rows;
  p.lambda = lambda;
  Scene s;
  try {
    s = load_scene(at.file, {{"dem.packing", std::string("\"") + p.packing + "\""},
                             {"dem.spacing", num(p.spacing)},
                             {"dem.solver", std::string("\"") + p.solver + "\""},
                             {"dem.lambda", num(lambda)}});
  } catch (const InputError& e) {
    p.status = "skipped";
    p.note = e.what();
    return p;
  }
  if (solver == DemSolver::explicit_dynamics &&
      estimated_particles(s) > static_cast<double>(at.sweep.explicit_particles)) {
    p.status = "skipped";
    p.note = "explicit sweep bounded to about " + std::to_string(at.sweep.explicit_particles) +
             " particles";
    return p;
  }
  // The first run asks the FEM the point's questions (the reference at its places) and warms
  // the caches; the timed repetitions follow it.
  CompareOptions co;
  co.fem_cache_dir = at.o.fem_cache_dir;
  const CaseComparison c = compare_case(s, lambda, co);
  p.particles = c.dem.result.particles;
  p.bonds = c.dem.result.bond_count;
  p.model_mib = MemoryModel::dem_mib(static_cast<double>(p.particles),
                                     s.dem.solver == DemSolver::explicit_dynamics);
  if (c.dem.failed()) {
    p.status = "failed";
    p.note = c.dem.failure;
    return p;
  }
  time_dem_point(s, lambda, at.o.repetitions, p);
  for (const std::string& k : metrics)
    if (c.dem_metrics.count(k) && c.fem.metrics.count(k) && c.fem_verdicts.count(k))
      p.errors.push_back(error_of(k, c.dem_metrics.at(k), c.fem.metrics.at(k).value,
                                  c.fem_verdicts.at(k), c.analytic));
  std::ostringstream line;
  line << "  " << point_label(p) << ": " << std::setprecision(3) << p.wall.median * 1e3 << " ms";
  for (const PointError& e : p.errors)
    if (e.metric == "uy_max_mm")
      line << ", uy_max " << std::showpos << 100 * e.signed_rel << std::noshowpos << " %";
  at.say(line.str());
  return p;
}

// One FEM point: a degree and a level, asked at the scene's own particles (as the reference
// is). Its cost is the level's mesh, assembly, solve and the field's post-processing (what a
// user of that model pays), without the questions asked of it. Returns false past the DOF
// budget (and so for every finer level).
bool fem_point(const PointAt& at, int degree, int level, const CaseComparison& ref,
               const std::vector<std::string>& metrics, StudyPoint& p) {
  const Scene& base = at.base;
  p.method = "fem";
  p.degree = degree;
  p.level = level;
  p.packing = packing_name(base.dem.packing);
  p.spacing = base.dem.spacing;
  const double dofs = FemSettings::dofs_at(base.geometry, degree, level);
  if (dofs > static_cast<double>(base.fem.dof_budget())) return false;
  Scene s;
  try {
    s = load_scene(at.file, {{"fem.degree", std::to_string(degree)},
                             {"fem.first_level", std::to_string(level)},
                             {"fem.refinements", std::to_string(level)}});
  } catch (const InputError& e) {
    p.status = "skipped";
    p.note = e.what();
    return true;
  }
  CompareOptions co;
  co.run_dem = false;
  co.fem_cache_dir = at.o.fem_cache_dir;
  const CaseComparison c = compare_case(s, base.dem.lambda(), co);
  p.dofs = c.fem.finest.dofs;
  p.model_mib = MemoryModel::fem_mib(s.fem, static_cast<double>(p.dofs));
  p.is_reference = degree == base.fem.degree && level == ref.fem.finest.level &&
                   base.fem.first_level <= level;
  fem::SolveOptions fo;
  fo.degree = degree;
  fo.plane_strain = s.fem.plane_strain;
  fo.direct_solver = s.fem.solver;
  std::vector<double> t;
  const bool peak_ok = reset_peak();
  for (int r = 0; r < at.o.repetitions; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    fem::stack::solve_level(s, level, fo);
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  p.peak_rss_mib = peak_ok ? read_peak_mib() : NAN;
  p.wall = timing_of(t);
  for (const std::string& k : metrics)
    if (c.fem.metrics.count(k) && ref.fem.metrics.count(k) && ref.fem_verdicts.count(k))
      p.errors.push_back(error_of(k, c.fem.metrics.at(k).value, ref.fem.metrics.at(k).value,
                                  ref.fem_verdicts.at(k), ref.analytic));
  std::ostringstream line;
  line << "  " << point_label(p) << ": " << std::setprecision(3) << p.wall.median * 1e3 << " ms";
  at.say(line.str());
  return true;
}

}  // namespace

std::vector<SceneStudy> run_study(const StudyOptions& o, std::ostream* progress) {
  if (o.repetitions < 3)
    throw InputError("command line", "--repetitions", "must be >= 3 (median, min and max)");
  std::string dir;
  const std::vector<std::string> files = resolve_target(o, dir);
  // A family's scenes differ only in dem.spacing: one continuum problem, one sweep (over
  // every particle size), standing for all of them. Its base is the first by file name.
  std::vector<Scene> scenes;
  for (const auto& f : files) scenes.push_back(load_scene(f));
  const Scene& base = scenes.front();
  const Sweep w = sweep_of(base, o.quick);
  const long solves0 = fem::stack::solves_performed();
  const std::function<void(const std::string&)> say = [&](const std::string& line) {
    if (progress) *progress << line << std::endl;
  };
  SceneStudy st;
  st.scene = base;
  for (const Scene& s : scenes) st.members.push_back(s.name);
  st.metrics = scene_metrics(base);
  // Closed forms are taken from each comparison (c.analytic): the section resultants' forms
  // are evaluated at the cuts actually used, which move with the packing.
  const CaseComparison ref = reference_of(base, o, st);
  say("study " + base.name + ": reference " + st.reference_label);
  const PointAt at{files.front(), base, w, o, say};
  // The DEM: packings x sizes x solvers x lambdas.
  for (Packing pk : {Packing::square, Packing::square_centered, Packing::hexagonal})
    for (int rows : w.rows)
      for (DemSolver solver : {DemSolver::static_solve, DemSolver::explicit_dynamics})
        for (double lambda : base.dem.lambdas)
          st.points.push_back(dem_point(at, pk, rows, solver, lambda, st.metrics));
  // The FEM: degree 1 to 4, every level to the scene's refinements and its budget.
  for (int degree = 1; degree <= 4; ++degree)
    for (int level = 0; level <= w.max_level; ++level) {
      StudyPoint p;
      if (!fem_point(at, degree, level, ref, st.metrics, p)) break;
      st.points.push_back(p);
    }
  st.fem_solves = static_cast<int>(fem::stack::solves_performed() - solves0);
  flag_singular_in_particle_size(st);
  fit_scaling(st);
  find_cheapest(st);
  return {st};
}

}  // namespace bbm::compare

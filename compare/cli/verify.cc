// bbm verify: every scene of a folder, the column calibrations, the particle-size families,
// one report.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <map>

#include "cases/analytic.h"
#include "compare/cli/commands.h"
#include "compare/cli/shared.h"
#include "compare/report/case_report.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "compare/requirements.h"
#include "compare/studies/family.h"
#include "dem/calibrate.h"
#include "dem/policy.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

using namespace cli;
namespace fs = std::filesystem;

namespace {

// Every *.toml of the folder, loaded first: a bad scene stops the run before any result is
// written.
std::vector<Scene> load_scenes(const VerifyOptions& o) {
  if (!fs::is_directory(o.cases_dir))
    throw InputError("--cases", o.cases_dir, "not a folder of scene files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(o.cases_dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError("--cases", o.cases_dir, "holds no *.toml scene");
  std::vector<Scene> scenes;
  std::map<std::string, std::string> file_of_name;
  for (const auto& f : files) {
    scenes.push_back(load_scene(f));
    scene_metrics(scenes.back());  // compare.metrics, .require and .allow_unconverged names
    // A name is the stem of a case's files: a second case of that name would overwrite them.
    const auto [it, fresh] = file_of_name.emplace(scenes.back().name, f);
    if (!fresh)
      throw InputError(f, "name", "\"" + scenes.back().name + "\" is also the name of " +
                                      it->second + " (each case of a verify needs its own name)");
  }
  return scenes;
}

// The paper's calibration of lambda on every axial column with Table 1 values (section 3).
struct Calibrations {
  nlohmann::json json = nlohmann::json::array();
  std::ostringstream md;
};

void calibrate_columns(const std::vector<Scene>& scenes, const VerifyOptions& o,
                       std::ostream& out, Calibrations& cal, std::vector<std::string>& failures) {
  for (const Scene& s : scenes) {
    if (!(s.analytic == AnalyticKind::axial && s.paper && s.paper->lambdas.size() >= 2))
      continue;
    const dem::Calibration c = dem::calibrate(s, s.paper->lambdas);
    const CalibrationCheck chk = check_calibration(s, c);
    cal.json.push_back(calibration_json(s, c));
    if (!o.quiet)
      out << s.name << " (" << packing_name(s.dem.packing) << ", " << c.particles
          << " particles): Table 1 within " << fixed(100 * chk.worst_rel, 2) << "% (tolerance "
          << fixed(100 * s.paper->tolerance, 1) << "%) " << (chk.pass ? "pass" : "FAIL") << "\n"
          << calibration_table_text(s, c);
    cal.md << "### " << s.name << " (" << packing_name(s.dem.packing) << ", spacing "
           << s.dem.spacing << " m, " << c.particles << " particles, " << c.bonds << " bonds)\n\n"
           << calibration_table_md(s, c) << "\nTable 1 tolerance " << 100 * s.paper->tolerance
           << " %, worst difference " << fixed(100 * chk.worst_rel, 3) << " %: **"
           << (chk.pass ? "pass" : "FAIL") << "**\n\n";
    if (chk.checked && !chk.pass)
      failures.push_back(s.name + ": Table 1 difference " + fixed(100 * chk.worst_rel, 3) +
                         "% exceeds " + fixed(100 * s.paper->tolerance, 2) + "%");
  }
}

// One case's section of report.md.
std::string case_md(const CaseComparison& c) {
  const Scene& s = c.scene;
  std::ostringstream md;
  md << "### " << s.name << ": " << s.description << "\n\n"
     << packing_name(s.dem.packing) << ", spacing " << s.dem.spacing << " m, lambda "
     << c.lambda << ", " << c.dem.result.particles << " particles, "
     << c.dem.result.bond_count << " bonds, DEM " << fixed(c.dem.result.wall_s * 1e3, 1)
     << " ms; FEM Q" << c.scene.fem.degree << " " << c.fem.finest.dofs << " DOFs, "
     << c.fem.levels.size() << " levels, " << fixed(c.fem.wall_s * 1e3, 1) << " ms"
     << tolerance_note(c.fem) << ".\n\n"
     << (c.fem_degree_choice.empty() ? "" : c.fem_degree_choice + ".\n\n")
     << failure_md(c) << body_md(c) << "\n" << table3_md(c) << "\n" << extremes_md(c)
     << "\n" << uncertified_md(c) << reading_md(c) << "\n";
  return md.str();
}

// report.md: what the numbers are, the cases, the families, the gates, the calibrations.
std::string verify_md(const std::string& cases_md, const std::vector<FamilyTrend>& trends,
                      const std::vector<CaseComparison>& done, const std::string& cal_md,
                      double wall) {
  std::vector<const CaseComparison*> ptrs;
  for (const auto& c : done) ptrs.push_back(&c);
  std::ostringstream md;
  md << "# Verification report\n\n"
     << "DEM-BBM (Varga and Cermak 2023) against a converged plane-elasticity FEM reference. "
        "Every FEM value is the finest level of a convergence study and carries its verdict: "
        "converged (± a bound on its error from the last changes, fem_reference/convergence.cc), "
        "exact, not converged or undetermined (with the reason), or singular (growing at the "
        "corner's Williams rate, with the exponents and where it sits); DEM values are exact for "
        "the discrete model (static) or carry the explicit run's bound; gates apply to exact and "
        "converged values only. Stresses are compared coarse-grained: the consistent particle stress "
        "summed over windows of 2 x 2 primitive cells against the FEM averaged over the same "
        "windows, eq. (10) as printed beside it against disc averages. FEM field extremes at "
        "clamped corners do not converge and are flagged singular, never gated; so is a metric "
        "that grows as the discs shrink across a particle-size family.\n\n"
     << "## Table 3 and well-posed comparisons\n\n" << cases_md
     << "## Particle-size families\n\n" << families_md(trends) << "\n"
     << "## Gates\n\n" << gates_md(ptrs) << "\n"
     << "## Calibration of lambda on the axial column (section 3, Tables 1 and 2)\n\n"
     << cal_md << "\nTotal wall time " << fixed(wall, 2) << " s.\n";
  return md.str();
}

}  // namespace

int cmd_verify(const VerifyOptions& opt, std::ostream& out) {
  const auto t0 = std::chrono::steady_clock::now();
  VerifyOptions o = opt;
  if (o.cases_dir.empty()) o.cases_dir = default_cases_dir();
  if (o.out_dir.empty()) o.out_dir = default_verify_dir();
  std::vector<Scene> scenes = load_scenes(o);
  const bool root = fem::stack::rank() == 0;
  if (root)
    for (const Scene& s : scenes) warn_deprecated(s);
  for (Scene& s : scenes) dem::resolve_calibration(s, calibration_cache_dir());
  OutputFolder folder(o.out_dir, "--out", root, [&](const std::string& m) {
    if (!o.quiet) std::cerr << "bbm: note: " << m << "\n";
  });
  o.out_dir = folder.dir();  // every file of this verify is staged there first

  nlohmann::json results = nlohmann::json::array();
  std::string csv = csv_header();
  std::ostringstream cases_md;
  std::vector<std::string> failures, solver_failures;
  std::vector<CaseComparison> done;
  Calibrations cal;
  calibrate_columns(scenes, o, out, cal, failures);
  for (const Scene& s : scenes) {
    CompareOptions co;
    co.out_dir = o.out_dir;
    co.dem.threads = o.threads;
    co.fem_cache_dir = fem_cache_dir_of(o.fem_cache, o.fem_cache_dir);
    CaseComparison c = compare_case(s, s.dem.lambda(), co);
    check_finite(s, c.dem_metrics);
    if (root && !o.quiet) warn(c);  // --quiet: errors and failures only
    done.push_back(std::move(c));
  }
  // Across particle-size families first: it flags metrics singular and skips their gates.
  const std::vector<FamilyTrend> trends = particle_size_families(done);
  for (const CaseComparison& c : done) {
    results.push_back(in_place(case_json(c), folder));
    csv += csv_rows(c);
    if (!o.quiet) print_case(c, out);
    for (const auto& g : c.gates)
      if (!g.skipped && !g.pass) failures.push_back(gate_failure(c, g));
    add_unconverged(c, failures);
    if (c.dem.failed()) solver_failures.push_back(c.dem.failure);
    cases_md << case_md(c);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (root) {
    write_file_atomic((fs::path(o.out_dir) / "calibration.json").string(), cal.json.dump(2) + "\n");
    write_file_atomic((fs::path(o.out_dir) / "results.csv").string(), csv);
    write_file_atomic((fs::path(o.out_dir) / "report.md").string(),
                      folder.final_paths(verify_md(cases_md.str(), trends, done, cal.md.str(), wall)));
    write_file_atomic((fs::path(o.out_dir) / "results.json").string(), results.dump(2) + "\n");
    folder.commit();
  }
  for (const auto& f : failures) out << "FAIL " << f << "\n";
  const bool failed = !failures.empty() || !solver_failures.empty();
  if (!o.quiet || failed)
    out << "verify: " << scenes.size() << " scene(s), "
        << (failures.empty() && solver_failures.empty()
                ? "all checks pass"
                : std::to_string(failures.size() + solver_failures.size()) + " FAILED")
        << " in " << fixed(wall, 2) << " s; report in " << folder.target() << "/report.md\n";
  throw_solver_failures(solver_failures);
  return failures.empty() ? 0 : 1;
}

}  // namespace bbm::compare

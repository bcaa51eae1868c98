#include "compare/commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "cases/analytic.h"
#include "compare/report.h"
#include "dem/calibrate.h"
#include "dem/model.h"
#include "dem/run.h"

namespace bbm::compare {

namespace fs = std::filesystem;

std::vector<double> parse_lambda_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v) || !(v > 0.0) || v > 2.0)
      throw InputError("command line", "--lambdas",
                       "\"" + item + "\" is not a number in (0, 2]");
    out.push_back(v);
  }
  if (out.size() < 2) throw InputError("command line", "--lambdas", "give two or more values");
  return out;
}

namespace {

void check_finite(const Scene& s, const std::map<std::string, double>& m) {
  for (const auto& [k, v] : m)
    if (!std::isfinite(v))
      throw SolverError(s.name + ": metric " + k + " is not finite; nothing was written");
}

std::string fixed(double v, int prec) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

std::string sci(double v, int prec) {
  std::ostringstream o;
  o << std::scientific << std::setprecision(prec) << v;
  return o.str();
}

}  // namespace

int cmd_run(const RunOptions& o, std::ostream& out) {
  const Scene s = load_scene(o.scene, o.sets);
  const bool root = fem::MpiSession::rank() == 0;  // under mpirun only rank 0 talks and writes
  const bool quiet = o.quiet || !root;
  if (!o.out_dir.empty()) ensure_dir(o.out_dir);

  // The FEM reference once (it does not depend on lambda).
  nlohmann::json fem_json;
  if (o.fem) {
    // Every rank takes part in the FEM output (under MPI each writes its own piece).
    const std::string vtu =
        o.out_dir.empty() ? "" : (fs::path(o.out_dir) / ("fem_" + s.name + ".vtu")).string();
    const fem::Study st = run_fem_study(s, vtu);
    fem_json = fem_study_json(s, st);
    if (!quiet) {
      out << s.name << "  FEM Q" << s.fem.degree << " plane " << (s.fem.plane_strain ? "strain" : "stress")
          << ": " << st.levels.size() << " level(s), finest " << st.finest.dofs << " DOFs ("
          << st.finest.solver << (st.finest.ranks > 1 ? ", " + std::to_string(st.finest.ranks) + " ranks" : "")
          << "), " << fixed(st.wall_s * 1e3, 1) << " ms"
          << (st.reached_tolerance ? "" : " (tolerance not reached by fem.refinements)") << "\n";
      for (const char* k : {"uy_max_mm", "uy_mid_mm", "uy_top_mean_mm", "sx_max_mpa", "sx_min_mpa",
                            "txy_abs_mpa"}) {
        const fem::ConvergedMetric& m = st.metrics.at(k);
        out << "  " << std::left << std::setw(16) << k << std::right << std::setw(12)
            << fixed(m.value, 4);
        if (m.singular)
          out << "  singular (does not converge)";
        else if (m.exact)
          out << "  exact";
        else if (std::isfinite(m.error_estimate))
          out << "  +- " << sci(m.error_estimate, 1);
        out << "\n";
      }
    }
  }
  nlohmann::json all = nlohmann::json::array();
  for (double lam : (o.dem ? s.dem.lambdas : std::vector<double>{})) {
    dem::DemRunOptions ro;
    ro.threads = o.threads;
    ro.frame_every = o.frame_every;
    if (!o.out_dir.empty() && root) {
      ro.vtk_dir = o.out_dir;
      ro.vtk_prefix = "dem_" + s.name + (s.dem.lambdas.size() > 1 ? "_lambda" + fixed(lam, 3) : "");
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto last = t0;
    if (!quiet)
      ro.progress = [&](long step, double res) {
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last).count() < 1.0) return;
        last = now;
        const double el = std::chrono::duration<double>(now - t0).count();
        std::cerr << "  explicit: step " << step << ", residual " << sci(res, 2) << ", "
                  << static_cast<long>(step / el) << " steps/s\n";
      };
    const dem::DemRun run = dem::run_dem(s, lam, ro);
    const dem::Result& r = run.result;
    check_finite(s, r.metrics);
    all.push_back(dem_result_json(s, lam, run));
    if (o.fem) all.back()["fem"] = fem_json;
    if (!quiet && run.explicit_details) {
      const auto& e = *run.explicit_details;
      out << "  explicit " << dem::integrator_name(e.scheme) << ": " << e.stats.steps
          << " steps (spectrum allows " << std::lround(dem::optimal_steps(
                 e.spectrum.omega_min, e.spectrum.omega_max, s.dem.residual_tol))
          << "), dt = " << e.dt << " s = " << s.dem.dt_factor << " dt_crit, residual "
          << e.stats.residual << ", " << fixed(e.stats.wall_s * 1e3, 1) << " ms integrating + "
          << fixed(e.spectrum.wall_s * 1e3, 1) << " ms spectrum\n";
    }
    if (!quiet) {
      out << s.name << "  DEM " << packing_name(s.dem.packing) << " spacing " << s.dem.spacing
          << " m, lambda " << lam << ": " << r.particles << " particles, " << r.bond_count
          << " bonds, " << fixed(r.wall_s * 1e3, 1) << " ms\n";
      for (const char* k : {"uy_max_mm", "uy_mid_mm", "uy_top_mean_mm", "sx_max_mpa",
                            "sx_min_mpa", "txy_abs_mpa"})
        out << "  " << std::left << std::setw(16) << k << std::right << std::setw(12)
            << fixed(r.metrics.at(k), 4) << "\n";
    }
  }
  if (!o.dem) all.push_back({{"case", s.name}, {"scene", s.file}, {"fem", fem_json}});
  if (!root) return 0;
  const std::string dump = all.dump(2) + "\n";
  if (!o.out_dir.empty()) write_file_atomic((fs::path(o.out_dir) / "results.json").string(), dump);
  if (!o.json.empty()) write_file_atomic(o.json, dump);
  return 0;
}

int cmd_calibrate(const CalibrateOptions& o, std::ostream& out) {
  const Scene s = load_scene(o.scene, o.sets);
  std::vector<double> lambdas = o.lambdas;
  if (lambdas.empty()) lambdas = s.dem.lambdas;
  if (lambdas.size() < 2 && s.paper) lambdas = s.paper->lambdas;
  if (lambdas.size() < 2)
    throw InputError(s.file, "dem.lambda", "calibrate needs two or more lambdas (or --lambdas)");
  axial_reference_displacement(s);  // the scene must be an axial column
  const dem::Calibration c = dem::calibrate(s, lambdas);
  if (!o.quiet) {
    out << s.name << " (" << packing_name(s.dem.packing) << ", spacing " << s.dem.spacing
        << " m, " << c.particles << " particles, d_a = " << fixed(c.d_a_mm, 4) << " mm)\n"
        << calibration_table_text(s, c);
  }
  const CalibrationCheck chk = check_calibration(s, c);
  if (!o.json.empty()) write_file_atomic(o.json, calibration_json(s, c).dump(2) + "\n");
  return chk.pass ? 0 : 1;
}

int cmd_verify(const VerifyOptions& o, std::ostream& out) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!fs::is_directory(o.cases_dir))
    throw InputError("--cases", o.cases_dir, "not a folder of scene files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(o.cases_dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError("--cases", o.cases_dir, "holds no *.toml scene");
  ensure_dir(o.out_dir);

  // Load everything first: a bad scene stops the run before any result is written.
  std::vector<Scene> scenes;
  for (const auto& f : files) scenes.push_back(load_scene(f));

  nlohmann::json results = nlohmann::json::array(), calibrations = nlohmann::json::array();
  std::ostringstream md;
  md << "# Verification report\n\n";
  bool all_pass = true;
  std::vector<std::string> failures;

  md << "## Calibration of lambda on the axial column (paper section 3, Tables 1 and 2)\n\n";
  for (const Scene& s : scenes) {
    if (!(s.analytic == AnalyticKind::axial && s.paper && s.paper->lambdas.size() >= 2))
      continue;
    const dem::Calibration c = dem::calibrate(s, s.paper->lambdas);
    const CalibrationCheck chk = check_calibration(s, c);
    calibrations.push_back(calibration_json(s, c));
    out << s.name << " (" << packing_name(s.dem.packing) << ", " << c.particles
        << " particles): Table 1 within " << fixed(100 * chk.worst_rel, 2) << "% (tolerance "
        << fixed(100 * s.paper->tolerance, 1) << "%) " << (chk.pass ? "PASS" : "FAIL") << "\n";
    if (!o.quiet) out << calibration_table_text(s, c);
    md << "### " << s.name << " (" << packing_name(s.dem.packing) << ", spacing "
       << s.dem.spacing << " m, " << c.particles << " particles, " << c.bonds << " bonds)\n\n"
       << calibration_table_md(s, c) << "\nTable 1 tolerance " << 100 * s.paper->tolerance
       << " %, worst difference " << fixed(100 * chk.worst_rel, 3) << " %: **"
       << (chk.pass ? "pass" : "FAIL") << "**\n\n";
    if (chk.checked && !chk.pass) {
      all_pass = false;
      failures.push_back(s.name + ": Table 1 difference " + fixed(100 * chk.worst_rel, 3) +
                         "% exceeds " + fixed(100 * s.paper->tolerance, 2) + "%");
    }
  }

  md << "## DEM runs\n\n| case | particles | bonds | lambda | uy_max_mm | sx_max_mpa | "
        "sx_min_mpa | txy_abs_mpa | wall [ms] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Scene& s : scenes) {
    const double lam = s.dem.lambda();
    const dem::DemRun run = dem::run_dem(s, lam);
    const dem::Result& r = run.result;
    check_finite(s, r.metrics);
    results.push_back(dem_result_json(s, lam, run));
    md << "| " << s.name << " | " << r.particles << " | " << r.bond_count << " | " << lam
       << " | " << fixed(r.metrics.at("uy_max_mm"), 4) << " | "
       << fixed(r.metrics.at("sx_max_mpa"), 3) << " | " << fixed(r.metrics.at("sx_min_mpa"), 3)
       << " | " << fixed(r.metrics.at("txy_abs_mpa"), 3) << " | " << fixed(r.wall_s * 1e3, 1)
       << " |\n";
    if (!o.quiet && s.paper && !s.paper->dem.empty()) {
      out << s.name << " DEM (" << r.particles << " particles) against the paper's DEM:\n";
      for (const auto& [k, v] : s.paper->dem)
        if (r.metrics.count(k))
          out << "  " << std::left << std::setw(14) << k << std::right << std::setw(10)
              << fixed(r.metrics.at(k), 4) << "  paper " << std::setw(8) << fixed(v, 3)
              << "  (" << fixed(100 * r.metrics.at(k) / v, 1) << "%)\n";
    }
  }

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  md << "\nTotal wall time " << fixed(wall, 2) << " s.\n";
  write_file_atomic((fs::path(o.out_dir) / "calibration.json").string(),
                    calibrations.dump(2) + "\n");
  write_file_atomic((fs::path(o.out_dir) / "results.json").string(), results.dump(2) + "\n");
  write_file_atomic((fs::path(o.out_dir) / "report.md").string(), md.str());
  for (const auto& f : failures) out << "FAIL " << f << "\n";
  out << "verify: " << scenes.size() << " scene(s), " << (all_pass ? "all checks pass" : "FAILED")
      << " in " << fixed(wall, 2) << " s; report in " << o.out_dir << "/report.md\n";
  return all_pass ? 0 : 1;
}

}  // namespace bbm::compare

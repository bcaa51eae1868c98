#include "dem/run.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "dem/diagnostics.h"
#include "dem/static_amg.h"
#include "dem/vtk_output.h"

namespace bbm::dem {

namespace fs = std::filesystem;

namespace {
std::string short_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2e", v);
  return b;
}
}  // namespace

double backward_error(const Model& m, const Eigen::VectorXd& u) {
  Eigen::VectorXd ku;
  internal_forces(m, u, ku);
  // The residual of the reduced system: free DOFs, each master with its slaves' residuals
  // (u_slave = c u_master, so the reduced row is r_master + c r_slave); held DOFs and slaves
  // carry the constraint forces and are left out.
  Eigen::VectorXd r = m.f_ext - ku, f = m.f_ext;
  std::vector<uint8_t> out(m.held.begin(), m.held.end());
  for (const Tie& t : m.ties) {
    r[t.master] += t.c * r[t.slave];
    f[t.master] += t.c * f[t.slave];
    out[t.slave] = 1;
  }
  double r2 = 0, f2 = 0;
  for (int d = 0; d < m.dofs(); ++d)
    if (!out[d]) {
      r2 += r[d] * r[d];
      f2 += f[d] * f[d];
    }
  return f2 > 0 ? std::sqrt(r2 / f2) : 0.0;
}

FrameEstimate estimate_frames(const Scene& scene, double lambda, long frame_every) {
  FrameEstimate e;
  const Model m = build_model(scene, lambda);
  const Integrator scheme = scene.dem.integrator == DemIntegrator::printed
                                ? Integrator::printed_eq2_4
                                : Integrator::central_difference;
  const Spectrum sp = estimate_spectrum(m);
  const Damping d = scene_damping(scene, scheme, sp);
  const double dt = scene.dem.dt ? *scene.dem.dt
                                 : scene.dem.dt_factor *
                                       critical_dt(scheme, d, sp.omega_min, sp.omega_max);
  const double decay = 1.0 - d.alpha * dt;
  e.steps = decay > 0.0 && decay < 1.0 ? 2.0 * std::log(scene.dem.residual_tol) / std::log(decay)
                                       : static_cast<double>(scene.dem.max_steps);
  e.steps = std::min(e.steps, static_cast<double>(scene.dem.max_steps));
  e.frames = std::floor(e.steps / static_cast<double>(frame_every)) + 2;
  e.bytes = e.frames * static_cast<double>(vtp_bytes(m.particles.size(), m.bonds.size()));
  return e;
}

namespace {

std::string path_in(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

// Converged, not exact: the iteration stopped at a relative energy error estimate of 1e-10
// (dem/static_amg.h); the bar is the larger of that, the last iterations' change and the
// bound at the largest displacement through its point compliance.
void iterative_verdicts(const StaticSolveInfo& info, double umax, DemRun& run) {
  const double rel = info.iterative_error;
  run.displacement = Verdict::converged_within(rel * umax);
  run.displacement.reason =
      "PCG + smoothed-aggregation multigrid (Trilinos ML, " + std::to_string(info.levels) +
      " levels), " + std::to_string(info.iterations) + " iterations; relative error " +
      short_number(rel) + " (energy-norm estimate " + short_number(info.energy_error) +
      ", bounded at the largest displacement through its point compliance)";
  // Forces and stresses: every bond's share of the error's energy is at most ||e||_K, so
  // each metric's bar follows from that one number (dem/force_bounds.h, compare/bars.h).
  run.energy_error = info.energy_norm_error;
  run.force = Verdict::converged_within(info.energy_norm_error);
  run.force.reason =
      "iterative static solve: energy-norm error ||u - u*||_K <= " +
      short_number(info.energy_norm_error) +
      " J^1/2 (error_estimate; the same estimate of the multigrid's smallest eigenvalue as "
      "the displacements'); each force and stress metric's bar is derived from it";
}

// The direct solve: exact, to the round-off the refinement step measured.
void direct_verdicts(const StaticSolveInfo& info, double umax, DemRun& run) {
  const double rel = std::isfinite(info.refinement_change) ? info.refinement_change : 0.0;
  run.displacement = Verdict::exact_value(rel * umax);
  run.displacement.reason = "direct solve (CHOLMOD LL^T), relative residual " +
                            short_number(run.backward_error) +
                            (std::isfinite(info.refinement_change)
                                 ? ", error to round-off: the refinement step changed x by " +
                                       short_number(info.refinement_change) + " relative"
                                 : "");
  run.force = run.displacement;
  run.force.error_estimate = rel;  // relative; compare.cc multiplies by each value
  run.force.reason += " (for forces and stresses error_estimate is that relative change)";
}

// dem.solver = "static": the solve, its post-processing and the verdicts of its answer.
void run_static_dem(const Scene& scene, double lambda, DemRun& run) {
  const auto t0 = std::chrono::steady_clock::now();
  run.model = build_model(scene, lambda);
  StaticSolveInfo info;
  const Eigen::VectorXd u = solve_static(run.model, &info);
  run.result = post_process(run.model, u);
  run.backward_error = backward_error(run.model, u);
  run.refinement_change = info.refinement_change;
  // Exact: the discrete model's answer to round-off. The error bar is that round-off, not 0:
  // the refinement step's change measures the first solve's forward error (cond(K) times its
  // backward error, 4e-7 relative at L/h = 200, compare/studies/failure_solver.cc), which bounds the
  // refined solution's to first order. In m, over the translations; compare.cc scales it per
  // metric (bearing plates' ties included: the tied solve refines the same way).
  double umax = 0;
  for (int k = 0; k < run.model.dofs(); ++k)
    if (k % 3 != 2) umax = std::max(umax, std::abs(u[k]));
  if (run.model.static_solver == DemStaticSolver::amg)
    iterative_verdicts(info, umax, run);
  else
    direct_verdicts(info, umax, run);
  if (scene.dem.static_solver == DemStaticSolver::automatic) {
    const std::string why = std::string("dem.static_solver = \"auto\" chose ") +
                            dem_static_solver_name(run.model.static_solver) + " for " +
                            std::to_string(run.model.particles.size()) +
                            " particles (the iterative solve from " +
                            std::to_string(kAutoAmgParticles) + "): ";
    run.displacement.reason = why + run.displacement.reason;
    run.force.reason = why + run.force.reason;
  }
  run.result.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The VTK frames of an explicit run (DemRunOptions::frame_every), into run.files, and the
// .pvd collection over them.
struct Frames {
  const std::string& dir;
  const std::string& stem;
  std::vector<std::string>& files;
  std::vector<std::pair<double, std::string>> list;
  long last_frame = -1;

  void frame(const Model& model, long step, double dt, const Eigen::VectorXd& u,
             const Eigen::VectorXd& v) {
    char name[64];
    std::snprintf(name, sizeof name, "_%08ld.vtp", step);
    const std::string file = stem + name;
    write_vtp(path_in(dir, file), model, post_process(model, u), v);
    list.emplace_back(step * dt, file);
    files.push_back(path_in(dir, file));
    last_frame = step;
  }

  // After the run: its last step, where it stopped, unless a frame is there; then the .pvd.
  void finish(const Model& model, const Result& result, const ExplicitRun& e) {
    if (last_frame != e.stats.steps) {  // the last step, where the run stopped
      char name[64];
      std::snprintf(name, sizeof name, "_%08ld.vtp", e.stats.steps);
      const std::string last = stem + name;
      write_vtp(path_in(dir, last), model, result, e.velocity);
      list.emplace_back(e.stats.steps * e.dt, last);
      files.push_back(path_in(dir, last));
    }
    write_pvd(path_in(dir, stem + ".pvd"), list);
    files.push_back(path_in(dir, stem + ".pvd"));
  }
};

// The verdicts of an explicit run's answer: bounded through omega_min when it converged, not
// converged (with why) when it stopped short or went unstable.
void explicit_verdicts(const Scene& scene, const ExplicitRun& er, DemRun& run) {
  if (er.failed()) {
    run.failure = er.failure_message(scene.name, scene.dem.residual_tol, scene.dem.max_steps);
    const std::string why = er.stats.outcome == Outcome::unstable
                                ? "solver: explicit run unstable at step " +
                                      std::to_string(er.stats.steps)
                                : "max_steps: relative residual " +
                                      short_number(er.stats.residual) + " after " +
                                      std::to_string(er.stats.steps) + " steps";
    run.displacement = run.force = Verdict::with_reason(Status::not_converged, why);
  } else {
    run.displacement = Verdict::converged_within(er.translation_error);
    run.displacement.reason = "explicit: |u - u*|_M <= |M^-1/2 r| / omega_min^2 at relative "
                              "residual " + short_number(er.stats.residual);
    // Forces and stresses through the energy norm, as the iterative static solve's
    // (dem/force_bounds.h): |e|_K <= |M^-1/2 r| / omega_min.
    run.energy_error = er.energy_error;
    run.force = Verdict::converged_within(er.energy_error);
    run.force.reason = "explicit: energy-norm error |u - u*|_K <= |M^-1/2 r| / omega_min = " +
                       short_number(er.energy_error) +
                       " J^1/2 (error_estimate); each force and stress metric's bar is "
                       "derived from it";
  }
}

// dem.solver = "explicit": the run, with its frames when asked, and the verdicts of its answer.
void run_explicit_dem(const Scene& scene, double lambda, const DemRunOptions& o,
                      const std::string& stem, DemRun& run) {
  const bool vtk = !o.vtk_dir.empty();
  const Integrator scheme = scene.dem.integrator == DemIntegrator::printed
                                ? Integrator::printed_eq2_4
                                : Integrator::central_difference;
  Frames frames{o.vtk_dir, stem, run.files, {}, -1};
  auto tune = [&](ExplicitOptions& eo, const Model& model) {
    eo.on_check = o.progress;
    if (!vtk || o.frame_every <= 0) return;
    const double dt = eo.dt;
    const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.dofs());
    frames.frame(model, 0, dt, rest, rest);  // the state at rest: t = 0
    eo.frame_every = o.frame_every;
    eo.on_frame = [&, dt](long step, const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
      frames.frame(model, step, dt, u, v);
    };
  };
  ExplicitRun er = run_explicit(scene, lambda, scheme, o.threads, tune);
  run.model = std::move(er.model);
  run.result = er.result;
  explicit_verdicts(scene, er, run);
  run.explicit_details = std::move(er);
  if (vtk && o.frame_every > 0 && !run.result.stress.xx.empty())
    frames.finish(run.model, run.result, *run.explicit_details);
}

}  // namespace

DemRun run_dem(const Scene& scene, double lambda, const DemRunOptions& o) {
  DemRun run;
  const bool vtk = !o.vtk_dir.empty();
  const std::string stem = o.vtk_prefix.empty() ? "dem_" + scene.name : o.vtk_prefix;
  if (scene.dem.solver == DemSolver::static_solve)
    run_static_dem(scene, lambda, run);
  else
    run_explicit_dem(scene, lambda, o, stem, run);
  run.warnings = warnings(scene, run.model, lambda);
  if (run.explicit_details)
    for (const std::string& w : explicit_warnings(*run.explicit_details)) run.warnings.push_back(w);
  if (vtk && o.final_vtp && !run.result.stress.xx.empty()) {  // nothing finite after a blow-up
    const Eigen::VectorXd v = run.explicit_details ? run.explicit_details->velocity
                                                   : Eigen::VectorXd();
    write_vtp(path_in(o.vtk_dir, stem + ".vtp"), run.model, run.result, v);
    run.files.push_back(path_in(o.vtk_dir, stem + ".vtp"));
  }
  return run;
}

}  // namespace bbm::dem

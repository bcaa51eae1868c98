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

DemRun run_dem(const Scene& scene, double lambda, const DemRunOptions& o) {
  DemRun run;
  const bool vtk = !o.vtk_dir.empty();
  const std::string stem = o.vtk_prefix.empty() ? "dem_" + scene.name : o.vtk_prefix;
  auto path_of = [&](const std::string& name) { return (fs::path(o.vtk_dir) / name).string(); };
  if (scene.dem.solver == DemSolver::static_solve) {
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
    if (run.model.static_solver == DemStaticSolver::amg) {
      // Converged, not exact: the iteration stopped at a relative energy error estimate of 1e-10
      // (dem/static_amg.h); the bar is the larger of that, the last iterations' change and the
      // bound at the largest displacement through its point compliance.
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
    } else {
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
  } else {
    const Integrator scheme = scene.dem.integrator == DemIntegrator::printed
                                  ? Integrator::printed_eq2_4
                                  : Integrator::central_difference;
    std::vector<std::pair<double, std::string>> frames;
    long last_frame = -1;
    auto frame = [&](const Model& model, long step, double dt, const Eigen::VectorXd& u,
                     const Eigen::VectorXd& v) {
      char name[64];
      std::snprintf(name, sizeof name, "_%08ld.vtp", step);
      const std::string file = stem + name;
      write_vtp(path_of(file), model, post_process(model, u), v);
      frames.emplace_back(step * dt, file);
      run.files.push_back(path_of(file));
      last_frame = step;
    };
    auto tune = [&](ExplicitOptions& eo, const Model& model) {
      eo.on_check = o.progress;
      if (!vtk || o.frame_every <= 0) return;
      const double dt = eo.dt;
      const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.dofs());
      frame(model, 0, dt, rest, rest);  // the state at rest: t = 0
      eo.frame_every = o.frame_every;
      eo.on_frame = [&, dt](long step, const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
        frame(model, step, dt, u, v);
      };
    };
    ExplicitRun er = run_explicit(scene, lambda, scheme, o.threads, tune);
    run.model = std::move(er.model);
    run.result = er.result;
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
    run.explicit_details = std::move(er);
    if (vtk && o.frame_every > 0 && !run.result.stress.xx.empty()) {
      const ExplicitRun& e = *run.explicit_details;
      if (last_frame != e.stats.steps) {  // the last step, where the run stopped
        char name[64];
        std::snprintf(name, sizeof name, "_%08ld.vtp", e.stats.steps);
        const std::string last = stem + name;
        write_vtp(path_of(last), run.model, run.result, e.velocity);
        frames.emplace_back(e.stats.steps * e.dt, last);
        run.files.push_back(path_of(last));
      }
      write_pvd(path_of(stem + ".pvd"), frames);
      run.files.push_back(path_of(stem + ".pvd"));
    }
  }
  run.warnings = warnings(scene, run.model, lambda);
  if (run.explicit_details)
    for (const std::string& w : explicit_warnings(*run.explicit_details)) run.warnings.push_back(w);
  if (vtk && !run.result.stress.xx.empty()) {  // nothing finite to write after a blow-up
    const Eigen::VectorXd v = run.explicit_details ? run.explicit_details->velocity
                                                   : Eigen::VectorXd();
    write_vtp(path_of(stem + ".vtp"), run.model, run.result, v);
    run.files.push_back(path_of(stem + ".vtp"));
  }
  return run;
}

}  // namespace bbm::dem

// Plane elasticity with deal.II 9.4: the solver's mesh, the phases of a level in order, refinement
// and the public entry points (fem.h). The phases live in plane_elasticity_assembly.cc,
// plane_elasticity_solve.cc and plane_elasticity_output.cc, the manufactured solution in
// manufactured.cc; these are the suite's only translation units that include deal.II (each one
// costs about 30 s to compile), sharing plane_elasticity_internal.h.
//
// Physics: div sigma + f = 0 on the scene's rectangle, sigma = lambda tr(eps) I + 2 mu eps,
// with lambda replaced by lambda* = 2 lambda mu / (lambda + 2 mu) in plane stress. A line load
// q [N/m] on an edge is the traction q / b over the thickness b, so the 2D displacements are
// those of the body of thickness b. Supports hold the scene's components on their edge
// (Dirichlet), everything else is traction-free.
//
// Shape of the program (after deal.II's step-8 and step-40): setup_system, assemble_system,
// solve, extract (the CellField the sampler works on), output_results; a serial path with a
// sparse direct solver (CHOLMOD or UMFPACK, judged by its backward error after one refinement
// step) and an MPI path with p4est, Trilinos CG and ML AMG, chosen by the number of ranks.
#include <atomic>
#include <deal.II/base/mpi.h>
#include <deal.II/base/multithread_info.h>
#include <deal.II/base/utilities.h>
#include <deal.II/distributed/grid_refinement.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_refinement.h>

#include <chrono>
#include <cstdlib>

#include "cases/supports.h"
#include "fem_reference/fem.h"
#include "fem_reference/plane_elasticity_internal.h"

namespace bbm::fem {

namespace {

bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") ||
         std::getenv("PMIX_RANK");
}

// Base mesh: the rectangle in about-square cells, one across the shorter side, with mesh lines
// at every bearing's and patch load's ends (cases/supports.h: fem_mesh_steps); boundary ids
// 0 left, 1 right, 2 bottom, 3 top (colorize), which are bbm::Edge's values.
template <class Tria>
void make_base_mesh(Tria& tria, const Scene& s) {
  const auto steps = fem_mesh_steps(s);
  GridGenerator::subdivided_hyper_rectangle(tria, {steps[0], steps[1]}, Point<dim>(0, 0),
                                            Point<dim>(s.geometry.width, s.geometry.height), true);
}

// The solve counter lives here, in libbbm_fem.so, not in the deal.II-free cache.cc: that file is
// linked into the bbm executable too, and a counter there would be a second, never-counted copy.
std::atomic<long> g_solves{0};

}  // namespace

namespace internal {

bool mpi_active() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}

int world_size() {
  if (!mpi_active()) return 1;
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// deal.II's task pool runs on one thread in every process. With two threads the element
// stiffness came out different in the last bit (entries that are zero in exact arithmetic
// took different round-off, 1e-18 relative; every metric moved at 1e-14): results would depend
// on the machine's core count. The pool bought nothing measurable here (assembly is a serial
// loop, CHOLMOD and UMFPACK run on serial BLAS; fixed beam 50k DOFs: 1.23 s on either count),
// and the FEM's parallelism is MPI ranks, which MPI_InitFinalize already keeps at one thread.
void pin_task_pool() {
  static const bool once = [] {
    MultithreadInfo::set_thread_limit(1);
    return true;
  }();
  (void)once;
}

}  // namespace internal

// -------------------------------------------------------------------------------------------
// The solver.

Solver::Impl::Impl(const Scene& s, const SolveOptions& o)
    : scene(s),
      opt(o),
      lame_c{lame(s.material.young, s.material.poisson, o.plane_strain), s.material.stiffness},
      fe(FE_Q<dim>(o.degree), dim) {
  parallel = internal::world_size() > 1;
  if (parallel) {
    ptria = std::make_unique<parallel::distributed::Triangulation<dim>>(MPI_COMM_WORLD);
    make_base_mesh(*ptria, s);
  } else {
    tria = std::make_unique<Triangulation<dim>>();
    make_base_mesh(*tria, s);
  }
}

LevelSolution Solver::Impl::solve_serial() {
  const auto t0 = std::chrono::steady_clock::now();
  last_dh.reset();
  last_dh = std::make_unique<DoFHandler<dim>>(*tria);
  DoFHandler<dim>& dh = *last_dh;
  const std::unique_ptr<SerialSystem> sys = setup_serial_system(dh);
  assemble_serial_system(dh, *sys);
  LevelSolution out;
  const DirectSolve direct = solve_direct(*sys);
  out.backward_error = direct.backward_error;
  out.refinement_change = direct.refinement_change;
  out.condition_estimate = direct.condition_estimate;
  sys->constraints.distribute(sys->u);
  out.level = level;
  out.dofs = dh.n_dofs();
  out.cells = tria->n_active_cells();
  out.solver = opt.direct_solver;
  out.kelly_estimate = estimate_serial(dh, sys->u);
  CellField field = field_serial(dh, sys->u);
  last_u = sys->u;
  if (!opt.vtu_path.empty()) output(dh, sys->u);
  out.sampler = Sampler(std::move(field), scene.geometry.thickness);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

LevelSolution Solver::Impl::solve_parallel() {
  const auto t0 = std::chrono::steady_clock::now();
  MPI_Comm comm = MPI_COMM_WORLD;
  last_ug.reset();
  last_dh.reset();
  last_dh = std::make_unique<DoFHandler<dim>>(*ptria);
  DoFHandler<dim>& dh = *last_dh;
  const std::unique_ptr<DistributedSystem> sys = setup_distributed_system(dh);
  assemble_distributed_system(dh, *sys);
  const unsigned iterations = solve_cg_amg(dh, *sys);
  sys->constraints.distribute(sys->u);
  TrilinosWrappers::MPI::Vector ug(sys->owned, sys->relevant, comm);
  ug = sys->u;

  LevelSolution out;
  out.level = level;
  out.dofs = dh.n_dofs();
  out.cells = ptria->n_global_active_cells();
  out.ranks = Utilities::MPI::n_mpi_processes(comm);
  out.solver = "cg+amg";
  out.iterations = iterations;
  out.kelly_estimate = estimate_distributed(dh, ug);
  CellField field = field_distributed(dh, ug);
  last_ug = std::make_unique<TrilinosWrappers::MPI::Vector>(ug);
  if (!opt.vtu_path.empty()) output_parallel(dh, ug);
  out.sampler = Sampler(std::move(field), scene.geometry.thickness);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void Solver::Impl::refine() {
  last_ug.reset();  // the stored solution belongs to the mesh about to change
  last_u.reinit(0);
  last_dh.reset();
  // Kelly marking refines the top 30 % of the cells, rounded down: on a base mesh of fewer
  // than four cells (a 2 x 1 block has two) that is no cell at all, and the "next level"
  // would be the same mesh solved again. Its unchanged values would then read as converged
  // to round-off. Such a mesh is refined uniformly instead (every cell is in the top 30 %).
  const double active = parallel ? static_cast<double>(ptria->n_global_active_cells())
                                 : static_cast<double>(tria->n_active_cells());
  if (!opt.adaptive || last_indicators.size() == 0 || 0.3 * active < 1.0) {
    mesh().refine_global(1);
  } else if (parallel) {
    parallel::distributed::GridRefinement::refine_and_coarsen_fixed_number(
        *ptria, last_indicators, 0.3, 0.0);
    ptria->execute_coarsening_and_refinement();
  } else {
    GridRefinement::refine_and_coarsen_fixed_number(*tria, last_indicators, 0.3, 0.0);
    tria->execute_coarsening_and_refinement();
  }
  ++level;
}

Solver::Solver(const Scene& s, const SolveOptions& o) {
  internal::pin_task_pool();
  impl_ = std::make_unique<Impl>(s, o);
}
Solver::~Solver() = default;
LevelSolution Solver::solve() {
  count_solve();
  if (impl_->opt.fail_at_level == impl_->level)
    throw SolverError("FEM: " + impl_->opt.direct_solver + " solve of level " +
                      std::to_string(impl_->level) + " failed (fault injected for a test)");
  return impl_->parallel ? impl_->solve_parallel() : impl_->solve_serial();
}
void Solver::refine() { impl_->refine(); }
std::vector<std::string> Solver::write_vtu(const std::string& path) {
  if (!impl_->last_dh) throw SolverError("FEM: nothing solved yet to write");
  return impl_->parallel ? impl_->output_parallel(*impl_->last_dh, *impl_->last_ug, path)
                         : impl_->output(*impl_->last_dh, impl_->last_u, path);
}
int Solver::level() const { return impl_->level; }

long solves_performed() { return g_solves.load(); }
void count_solve() { ++g_solves; }

LevelSolution solve_level(const Scene& s, int level, const SolveOptions& o) {
  SolveOptions uniform = o;
  uniform.adaptive = false;
  Solver solver(s, uniform);
  for (int l = 0; l < level; ++l) solver.refine();
  return solver.solve();
}

// -------------------------------------------------------------------------------------------
// MPI.

struct MpiSession::Impl {
  std::unique_ptr<Utilities::MPI::MPI_InitFinalize> init;
};

MpiSession::MpiSession(int& argc, char**& argv, bool force) : impl_(std::make_unique<Impl>()) {
  if (force || launched_by_mpirun())
    impl_->init = std::make_unique<Utilities::MPI::MPI_InitFinalize>(argc, argv, 1);
}
MpiSession::~MpiSession() = default;
int MpiSession::rank() {
  if (!internal::mpi_active()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int MpiSession::size() { return internal::world_size(); }

}  // namespace bbm::fem

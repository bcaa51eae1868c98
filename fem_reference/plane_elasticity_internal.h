// Private to the plane-elasticity solver's translation units (fem_reference/plane_elasticity*.cc):
// the constitutive law, the two linear systems and Solver::Impl, whose phases those files
// define. Includes deal.II, so nothing outside them may include it (fem.h stays plain C++).
//
//   plane_elasticity.cc           the mesh, the level's phases in order, refinement, the API
//   plane_elasticity_assembly.cc  constraints (supports, bearings), setup and assembly
//   plane_elasticity_solve.cc     the sparse direct solves (serial) and CG + AMG (MPI)
//   plane_elasticity_output.cc    Kelly indicators, the CellField, the .vtu files
#pragma once

#include <deal.II/base/index_set.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fem_reference/fem.h"

namespace bbm::fem {

using namespace dealii;

namespace internal {

constexpr int dim = 2;

bool mpi_active();
int world_size();
// deal.II's task pool on one thread (plane_elasticity.cc says why); idempotent.
void pin_task_pool();

// The constitutive law: isotropic (Lame constants, from E and nu) or the scene's orthotropic
// plane stiffness material.stiffness = [C11, C12, C22, C66] (Voigt, engineering shear gamma =
// 2 eps_xy). The isotropic path keeps the Lame form, so a scene without the key assembles the
// same floating-point operations as before it existed. For isotropic C (C11 = C22 = lambda +
// 2 mu, C12 = lambda, C66 = mu) the two forms agree in exact arithmetic:
//   e^T C e' = (lambda + 2 mu)(exx exx' + eyy eyy') + lambda (exx eyy' + eyy exx')
//              + mu (2 exy)(2 exy') = lambda tr e tr e' + 2 mu e : e'.
struct Law {
  Lame lame;
  std::optional<std::array<double, 4>> C;
  // a(e, e') = sigma(e) : e', the bilinear form's integrand.
  double energy(const SymmetricTensor<2, dim>& a, const SymmetricTensor<2, dim>& b) const {
    if (!C) return lame.lambda * trace(a) * trace(b) + 2 * lame.mu * (a * b);
    const auto& c = *C;
    return c[0] * a[0][0] * b[0][0] + c[1] * (a[0][0] * b[1][1] + a[1][1] * b[0][0]) +
           c[2] * a[1][1] * b[1][1] + c[3] * (2 * a[0][1]) * (2 * b[0][1]);
  }
  // sigma_xx, sigma_yy, tau_xy from the strain.
  std::array<double, 3> stress(double exx, double eyy, double exy) const {
    if (!C) {
      const double tr = exx + eyy;
      return {lame.lambda * tr + 2 * lame.mu * exx, lame.lambda * tr + 2 * lame.mu * eyy,
              2 * lame.mu * exy};
    }
    const auto& c = *C;
    return {c[0] * exx + c[1] * eyy, c[1] * exx + c[2] * eyy, c[3] * 2 * exy};
  }
};

// The serial path's system: K u = rhs with the constraints (supports, bearings, hanging nodes)
// condensed in. Not movable: K refers to sp.
struct SerialSystem {
  explicit SerialSystem(types::global_dof_index n) : rhs(n), u(n) {}
  AffineConstraints<double> constraints;
  SparsityPattern sp;
  SparseMatrix<double> K;
  Vector<double> rhs, u;
};

// The MPI path's system, over the DOFs this rank owns; the constraints over those it sees.
struct DistributedSystem {
  DistributedSystem(const IndexSet& owned_, const IndexSet& relevant_, MPI_Comm comm)
      : owned(owned_), relevant(relevant_), constraints(relevant_), rhs(owned_, comm),
        u(owned_, comm) {}
  IndexSet owned, relevant;
  AffineConstraints<double> constraints;
  TrilinosWrappers::SparseMatrix K;
  TrilinosWrappers::MPI::Vector rhs, u;
};

}  // namespace internal

using internal::dim;

struct Solver::Impl {
  using Law = internal::Law;
  using SerialSystem = internal::SerialSystem;
  using DistributedSystem = internal::DistributedSystem;

  const Scene& scene;
  SolveOptions opt;
  Law lame_c;  // the constitutive law (Lame constants or material.stiffness)
  FESystem<dim> fe;
  int level = 0;
  bool parallel = false;
  std::unique_ptr<Triangulation<dim>> tria;
  std::unique_ptr<parallel::distributed::Triangulation<dim>> ptria;
  Vector<float> last_indicators;  // Kelly, per active cell (serial) / locally owned (MPI)
  // The last solution, kept for output (the DoFHandler must outlive its vectors).
  std::unique_ptr<DoFHandler<dim>> last_dh;
  Vector<double> last_u;
  std::unique_ptr<TrilinosWrappers::MPI::Vector> last_ug;  // MPI only: Trilinos needs MPI up
  // The bearings' masters (add_bearings), which may live off this rank.
  std::vector<types::global_dof_index> bearing_masters;

  // plane_elasticity.cc: the mesh and the level's phases in order.
  Impl(const Scene& s, const SolveOptions& o);
  Triangulation<dim>& mesh() { return parallel ? *ptria : *tria; }
  LevelSolution solve_serial();
  LevelSolution solve_parallel();
  void refine();

  // plane_elasticity_assembly.cc
  void make_constraints(const DoFHandler<dim>& dh, AffineConstraints<double>& c);
  void add_bearings(const DoFHandler<dim>& dh, AffineConstraints<double>& c);
  std::unique_ptr<SerialSystem> setup_serial_system(DoFHandler<dim>& dh);
  void assemble_serial_system(const DoFHandler<dim>& dh, SerialSystem& sys);
  std::unique_ptr<DistributedSystem> setup_distributed_system(DoFHandler<dim>& dh);
  void assemble_distributed_system(const DoFHandler<dim>& dh, DistributedSystem& sys);

  // plane_elasticity_solve.cc
  struct DirectSolve {
    double backward_error = NAN, refinement_change = NAN, condition_estimate = NAN;
  };
  DirectSolve solve_direct(SerialSystem& sys);  // sys.u = K^-1 rhs, judged
  unsigned solve_cg_amg(const DoFHandler<dim>& dh, DistributedSystem& sys);  // its iterations

  // plane_elasticity_output.cc
  double estimate_serial(const DoFHandler<dim>& dh, const Vector<double>& u);
  double estimate_distributed(const DoFHandler<dim>& dh, const TrilinosWrappers::MPI::Vector& u);
  CellField field_serial(const DoFHandler<dim>& dh, const Vector<double>& u) const;
  CellField field_distributed(const DoFHandler<dim>& dh,
                              const TrilinosWrappers::MPI::Vector& u) const;
  std::vector<std::string> output(const DoFHandler<dim>& dh, const Vector<double>& u,
                                  std::string path = "");
  std::vector<std::string> output_parallel(const DoFHandler<dim>& dh,
                                           const TrilinosWrappers::MPI::Vector& u,
                                           std::string path = "");
};

}  // namespace bbm::fem

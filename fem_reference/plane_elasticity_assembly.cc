// Plane elasticity with deal.II: the constraints (supports, bearings, hanging nodes), the
// systems' setup and their assembly, serial and distributed (plane_elasticity.cc runs them).
#include <deal.II/base/function.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/utilities.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/numerics/vector_tools.h>

#include <set>

#include "cases/supports.h"
#include "fem_reference/bearings.h"
#include "fem_reference/fem.h"
#include "fem_reference/plane_elasticity_internal.h"

namespace bbm::fem {

namespace {

using internal::Law;

ComponentMask support_mask(const FESystem<dim>& fe, SupportKind k) {
  const FEValuesExtractors::Scalar ux(0), uy(1);
  switch (k) {
    case SupportKind::fixed:
    case SupportKind::pinned: return fe.component_mask(FEValuesExtractors::Vector(0));
    case SupportKind::roller_x: return fe.component_mask(uy);
    case SupportKind::roller_y: return fe.component_mask(ux);
    case SupportKind::none: break;
  }
  return ComponentMask(2, false);
}

// Cell-local contributions shared by both paths: stiffness, edge tractions.
struct LocalAssembler {
  const FESystem<dim>& fe;
  Law law;
  const Scene& scene;
  QGauss<dim> quad;
  QGauss<dim - 1> face_quad;
  FEValues<dim> fv;
  FEFaceValues<dim> ffv;
  FullMatrix<double> Ke;
  Vector<double> fe_rhs;
  const FEValuesExtractors::Vector disp{0};

  LocalAssembler(const FESystem<dim>& fe_, Law l, const Scene& s)
      : fe(fe_),
        law(l),
        scene(s),
        quad(fe_.degree + 1),
        face_quad(fe_.degree + 1),
        fv(fe_, quad, update_gradients | update_JxW_values),
        ffv(fe_, face_quad, update_values | update_JxW_values),
        Ke(fe_.n_dofs_per_cell(), fe_.n_dofs_per_cell()),
        fe_rhs(fe_.n_dofs_per_cell()) {}

  template <class Cell>
  void run(const Cell& cell) {
    fv.reinit(cell);
    Ke = 0;
    fe_rhs = 0;
    const unsigned n = fe.n_dofs_per_cell();
    for (unsigned q = 0; q < quad.size(); ++q) {
      const double JxW = fv.JxW(q);
      for (unsigned i = 0; i < n; ++i) {
        const SymmetricTensor<2, dim> ei = fv[disp].symmetric_gradient(i, q);
        for (unsigned j = i; j < n; ++j) {
          const SymmetricTensor<2, dim> ej = fv[disp].symmetric_gradient(j, q);
          // a(u, v) = lambda div u div v + 2 mu eps(u) : eps(v), or eps(v)^T C eps(u)
          Ke(i, j) += law.energy(ei, ej) * JxW;
        }
      }
    }
    for (unsigned i = 0; i < n; ++i)
      for (unsigned j = 0; j < i; ++j) Ke(i, j) = Ke(j, i);
    for (const auto f : cell->face_indices()) {
      if (!cell->face(f)->at_boundary()) continue;
      const auto id = cell->face(f)->boundary_id();
      if (id > 3) continue;
      // The edge's load and the patches on it (mesh lines at their ends: a face is in or out).
      const Point<dim> mid = cell->face(f)->center();
      const Vec2 q = line_load_at(scene, static_cast<Edge>(id),
                                  along(static_cast<Edge>(id), mid[0], mid[1]));
      if (q.x == 0.0 && q.y == 0.0) continue;
      ffv.reinit(cell, f);
      // Traction = line load / thickness [Pa]; the 2D problem is per unit thickness.
      const Tensor<1, dim> t({q.x / scene.geometry.thickness, q.y / scene.geometry.thickness});
      for (unsigned q = 0; q < face_quad.size(); ++q)
        for (unsigned i = 0; i < n; ++i) fe_rhs(i) += ffv[disp].value(i, q) * t * ffv.JxW(q);
    }
  }
};

// The boundary DOFs of the edges that carry a bearing, from every rank: (dof, component, x, y,
// constrained) as plain data for fem_reference/bearings.cc.
std::vector<BoundaryDof> bearing_edge_dofs(const Scene& scene, const FESystem<dim>& fe,
                                           const DoFHandler<dim>& dh,
                                           const AffineConstraints<double>& c, bool parallel) {
  std::set<types::boundary_id> edges;
  for (const Bearing& b : scene.bearings) edges.insert(static_cast<types::boundary_id>(b.edge));
  const Quadrature<dim - 1> nodes(fe.get_unit_face_support_points());
  FEFaceValues<dim> fv(fe, nodes, update_quadrature_points);
  std::vector<types::global_dof_index> dofs(fe.n_dofs_per_face());
  std::vector<double> mine;  // (dof, component, x, y, constrained) per boundary DOF
  for (const auto& cell : dh.active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    for (const auto f : cell->face_indices()) {
      if (!cell->face(f)->at_boundary() || !edges.count(cell->face(f)->boundary_id())) continue;
      fv.reinit(cell, f);
      cell->face(f)->get_dof_indices(dofs);
      for (unsigned i = 0; i < dofs.size(); ++i)
        mine.insert(mine.end(), {static_cast<double>(dofs[i]),
                                 static_cast<double>(fe.face_system_to_component_index(i).first),
                                 fv.quadrature_point(i)[0], fv.quadrature_point(i)[1],
                                 c.is_constrained(dofs[i]) ? 1.0 : 0.0});
    }
  }
  std::vector<BoundaryDof> all;
  const auto take = [&](const std::vector<double>& v) {
    for (size_t k = 0; k + 4 < v.size(); k += 5)
      all.push_back({static_cast<long>(v[k]), static_cast<int>(v[k + 1]), v[k + 2], v[k + 3],
                     v[k + 4] != 0.0});
  };
  if (parallel)
    for (const auto& v : Utilities::MPI::all_gather(MPI_COMM_WORLD, mine)) take(v);
  else
    take(mine);
  return all;
}

}  // namespace

void Solver::Impl::make_constraints(const DoFHandler<dim>& dh, AffineConstraints<double>& c) {
  DoFTools::make_hanging_node_constraints(dh, c);
  for (Edge e : kAllEdges) {
    const SupportKind k = scene.support(e);
    if (k == SupportKind::none) continue;
    VectorTools::interpolate_boundary_values(dh, static_cast<types::boundary_id>(e),
                                             Functions::ZeroFunction<dim>(dim), c,
                                             support_mask(fe, k));
  }
  add_bearings(dh, c);
  c.close();
}

// Bearings: the boundary DOFs of the edges that carry one, from every rank, turned into
// constraint lines (fem_reference/bearings.cc); a master may live off this rank, so its row
// joins the sparsity pattern (bearing_masters).
void Solver::Impl::add_bearings(const DoFHandler<dim>& dh, AffineConstraints<double>& c) {
  bearing_masters.clear();
  if (scene.bearings.empty()) return;
  const std::vector<BoundaryDof> all = bearing_edge_dofs(scene, fe, dh, c, parallel);
  for (const ConstraintLine& l : bearing_constraints(scene, all)) {
    for (const auto& e : l.entries) bearing_masters.push_back(e.first);
    if (!c.can_store_line(l.slave) || c.is_constrained(l.slave)) continue;
    c.add_line(l.slave);
    for (const auto& [m, w] : l.entries) c.add_entry(l.slave, m, w);
  }
}

// -------------------------------------------------------------------------------------------
// Serial: every cell, one process.

std::unique_ptr<Solver::Impl::SerialSystem> Solver::Impl::setup_serial_system(
    DoFHandler<dim>& dh) {
  dh.distribute_dofs(fe);
  auto sys = std::make_unique<SerialSystem>(dh.n_dofs());
  make_constraints(dh, sys->constraints);
  DynamicSparsityPattern dsp(dh.n_dofs());
  DoFTools::make_sparsity_pattern(dh, dsp, sys->constraints, false);
  sys->sp.copy_from(dsp);
  sys->K.reinit(sys->sp);
  return sys;
}

void Solver::Impl::assemble_serial_system(const DoFHandler<dim>& dh, SerialSystem& sys) {
  LocalAssembler la(fe, lame_c, scene);
  std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
  for (const auto& cell : dh.active_cell_iterators()) {
    la.run(cell);
    cell->get_dof_indices(dofs);
    sys.constraints.distribute_local_to_global(la.Ke, la.fe_rhs, dofs, sys.K, sys.rhs);
  }
}

// -------------------------------------------------------------------------------------------
// MPI: the cells this rank owns, p4est's partition.

std::unique_ptr<Solver::Impl::DistributedSystem> Solver::Impl::setup_distributed_system(
    DoFHandler<dim>& dh) {
  MPI_Comm comm = MPI_COMM_WORLD;
  dh.distribute_dofs(fe);
  const IndexSet owned = dh.locally_owned_dofs();
  IndexSet relevant;
  DoFTools::extract_locally_relevant_dofs(dh, relevant);
  auto sys = std::make_unique<DistributedSystem>(owned, relevant, comm);
  make_constraints(dh, sys->constraints);
  IndexSet rows = relevant;  // and the bearings' masters, which may live off this rank
  for (const auto d : bearing_masters) rows.add_index(d);
  rows.compress();
  DynamicSparsityPattern dsp(rows);
  DoFTools::make_sparsity_pattern(dh, dsp, sys->constraints, false);
  SparsityTools::distribute_sparsity_pattern(dsp, owned, comm, rows);
  sys->K.reinit(owned, owned, dsp, comm);
  return sys;
}

void Solver::Impl::assemble_distributed_system(const DoFHandler<dim>& dh,
                                               DistributedSystem& sys) {
  LocalAssembler la(fe, lame_c, scene);
  std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
  for (const auto& cell : dh.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    la.run(cell);
    cell->get_dof_indices(dofs);
    sys.constraints.distribute_local_to_global(la.Ke, la.fe_rhs, dofs, sys.K, sys.rhs);
  }
  sys.K.compress(VectorOperation::add);
  sys.rhs.compress(VectorOperation::add);
}

}  // namespace bbm::fem

// The manufactured solution with deal.II (fem.h, manufactured_study): a plain step-8 program on
// the unit square, all edges Dirichlet, whose L2 and H1 errors show the element's orders.
#include <deal.II/base/function.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/vector_tools.h>

#include <cmath>

#include "fem_reference/fem.h"
#include "fem_reference/plane_elasticity_internal.h"

namespace bbm::fem {

namespace {

// u = (sin(pi x) sin(pi y), x (1 - x) y (1 - y)), zero on the unit square's boundary.
class Exact : public Function<dim> {
 public:
  Exact() : Function<dim>(dim) {}
  double value(const Point<dim>& p, unsigned c) const override {
    const double x = p[0], y = p[1];
    return c == 0 ? std::sin(M_PI * x) * std::sin(M_PI * y) : x * (1 - x) * y * (1 - y);
  }
  Tensor<1, dim> gradient(const Point<dim>& p, unsigned c) const override {
    const double x = p[0], y = p[1];
    Tensor<1, dim> g;
    if (c == 0) {
      g[0] = M_PI * std::cos(M_PI * x) * std::sin(M_PI * y);
      g[1] = M_PI * std::sin(M_PI * x) * std::cos(M_PI * y);
    } else {
      g[0] = (1 - 2 * x) * y * (1 - y);
      g[1] = x * (1 - x) * (1 - 2 * y);
    }
    return g;
  }
};

// f = -div sigma = -[(lambda + mu) grad div u + mu laplace u], by hand from Exact.
Tensor<1, dim> body_force(const Point<dim>& p, Lame l) {
  const double x = p[0], y = p[1];
  const double ss = std::sin(M_PI * x) * std::sin(M_PI * y);
  const double cc = std::cos(M_PI * x) * std::cos(M_PI * y);
  const double gdx = -M_PI * M_PI * ss + (1 - 2 * x) * (1 - 2 * y);
  const double gdy = M_PI * M_PI * cc - 2 * x * (1 - x);
  const double lapx = -2 * M_PI * M_PI * ss, lapy = -2 * y * (1 - y) - 2 * x * (1 - x);
  Tensor<1, dim> f;
  f[0] = -((l.lambda + l.mu) * gdx + l.mu * lapx);
  f[1] = -((l.lambda + l.mu) * gdy + l.mu * lapy);
  return f;
}

}  // namespace

ManufacturedErrors manufactured_study(int degree, int levels) {
  internal::pin_task_pool();
  const Lame l{1.5, 1.0};
  ManufacturedErrors out;
  Triangulation<dim> tria;
  GridGenerator::hyper_cube(tria, 0, 1);
  tria.refine_global(1);
  FESystem<dim> fe(FE_Q<dim>(degree), dim);
  const FEValuesExtractors::Vector disp(0);
  for (int lev = 0; lev < levels; ++lev) {
    if (lev) tria.refine_global(1);
    DoFHandler<dim> dh(tria);
    dh.distribute_dofs(fe);
    AffineConstraints<double> c;
    VectorTools::interpolate_boundary_values(dh, 0, Functions::ZeroFunction<dim>(dim), c);
    c.close();
    DynamicSparsityPattern dsp(dh.n_dofs());
    DoFTools::make_sparsity_pattern(dh, dsp, c, false);
    SparsityPattern sp;
    sp.copy_from(dsp);
    SparseMatrix<double> K(sp);
    Vector<double> rhs(dh.n_dofs()), u(dh.n_dofs());
    QGauss<dim> quad(degree + 2);
    FEValues<dim> fv(fe, quad, update_values | update_gradients | update_JxW_values |
                                   update_quadrature_points);
    const unsigned n = fe.n_dofs_per_cell();
    FullMatrix<double> Ke(n, n);
    Vector<double> fe_rhs(n);
    std::vector<types::global_dof_index> dofs(n);
    for (const auto& cell : dh.active_cell_iterators()) {
      fv.reinit(cell);
      Ke = 0;
      fe_rhs = 0;
      for (unsigned q = 0; q < quad.size(); ++q) {
        const Tensor<1, dim> f = body_force(fv.quadrature_point(q), l);
        for (unsigned i = 0; i < n; ++i) {
          const auto ei = fv[disp].symmetric_gradient(i, q);
          for (unsigned j = 0; j < n; ++j) {
            const auto ej = fv[disp].symmetric_gradient(j, q);
            Ke(i, j) += (l.lambda * trace(ei) * trace(ej) + 2 * l.mu * (ei * ej)) * fv.JxW(q);
          }
          fe_rhs(i) += fv[disp].value(i, q) * f * fv.JxW(q);
        }
      }
      cell->get_dof_indices(dofs);
      c.distribute_local_to_global(Ke, fe_rhs, dofs, K, rhs);
    }
    SparseDirectUMFPACK direct;
    direct.initialize(K);
    direct.vmult(u, rhs);
    c.distribute(u);
    Vector<float> diff(tria.n_active_cells());
    const Exact exact;
    VectorTools::integrate_difference(dh, u, exact, diff, QGauss<dim>(degree + 3),
                                      VectorTools::L2_norm);
    const double l2 = VectorTools::compute_global_error(tria, diff, VectorTools::L2_norm);
    VectorTools::integrate_difference(dh, u, exact, diff, QGauss<dim>(degree + 3),
                                      VectorTools::H1_seminorm);
    const double h1 = VectorTools::compute_global_error(tria, diff, VectorTools::H1_seminorm);
    out.h.push_back(1.0 / std::pow(2.0, lev + 1));
    out.l2.push_back(l2);
    out.h1.push_back(h1);
    out.dofs.push_back(dh.n_dofs());
  }
  return out;
}

}  // namespace bbm::fem

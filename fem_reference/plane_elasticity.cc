// Plane elasticity with deal.II 9.4: the one translation unit of the suite that includes
// deal.II (each one costs about 30 s to compile).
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
#include <deal.II/base/function.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/multithread_info.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/utilities.h>
#include <deal.II/distributed/grid_refinement.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_refinement.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/error_estimator.h>
#include <deal.II/numerics/vector_tools.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cases/files.h"
#include "cases/supports.h"
#include "fem_reference/bearings.h"
#include "fem_reference/fem.h"

#include <Eigen/CholmodSupport>
#include <omp.h>
#include <Eigen/Sparse>

namespace bbm::fem {

using namespace dealii;
namespace fs = std::filesystem;

namespace {

constexpr int dim = 2;

bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") ||
         std::getenv("PMIX_RANK");
}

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

// sigma_xx, sigma_yy, tau_xy and von Mises (plane stress) from the displacement gradient,
// at every output point: what ParaView shows beside the DEM's particle stresses.
class StressPostprocessor : public DataPostprocessor<dim> {
 public:
  explicit StressPostprocessor(Law l) : l_(l) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<dim>& in,
                             std::vector<Vector<double>>& out) const override {
    for (unsigned int q = 0; q < in.solution_gradients.size(); ++q) {
      const auto& g = in.solution_gradients[q];
      const double exx = g[0][0], eyy = g[1][1], exy = 0.5 * (g[0][1] + g[1][0]);
      const auto [sxx, syy, sxy] = l_.stress(exx, eyy, exy);
      out[q](0) = sxx;
      out[q](1) = syy;
      out[q](2) = sxy;
      out[q](3) = std::sqrt(sxx * sxx - sxx * syy + syy * syy + 3 * sxy * sxy);
    }
  }
  std::vector<std::string> get_names() const override {
    return {"sigma_xx_Pa", "sigma_yy_Pa", "tau_xy_Pa", "von_mises_Pa"};  // units in the names
  }
  std::vector<DataComponentInterpretation::DataComponentInterpretation>
  get_data_component_interpretation() const override {
    return std::vector<DataComponentInterpretation::DataComponentInterpretation>(
        4, DataComponentInterpretation::component_is_scalar);
  }
  UpdateFlags get_needed_update_flags() const override { return update_gradients; }

 private:
  Law l_;
};

// Base mesh: the rectangle in about-square cells, one across the shorter side, with mesh lines
// at every bearing's and patch load's ends (cases/supports.h: fem_mesh_steps); boundary ids
// 0 left, 1 right, 2 bottom, 3 top (colorize), which are bbm::Edge's values.
template <class Tria>
void make_base_mesh(Tria& tria, const Scene& s) {
  const auto steps = fem_mesh_steps(s);
  GridGenerator::subdivided_hyper_rectangle(tria, {steps[0], steps[1]}, Point<dim>(0, 0),
                                            Point<dim>(s.geometry.width, s.geometry.height), true);
}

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

// Fill the CellField of every cell the caller owns: u and sigma at the (p+1)^2 Gauss points.
template <class DH, class Vec>
void extract(const DH& dh, const FESystem<dim>& fe, const Law& law, const Vec& u,
             CellField& field) {
  const int p = fe.degree, n = p + 1;
  QGauss<1> q1(n);
  QGauss<dim> q2(n);  // tensor product, x fastest: index a + n b
  field.degree = p;
  field.nodes.clear();
  for (unsigned k = 0; k < q1.size(); ++k) field.nodes.push_back(q1.point(k)[0]);
  FEValues<dim> fv(fe, q2, update_values | update_gradients | update_quadrature_points);
  const FEValuesExtractors::Vector disp(0);
  std::vector<Tensor<1, dim>> val(q2.size());
  std::vector<SymmetricTensor<2, dim>> eps(q2.size());
  for (const auto& cell : dh.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[disp].get_function_values(u, val);
    fv[disp].get_function_symmetric_gradients(u, eps);
    const Point<dim> lo = cell->vertex(0), hi = cell->vertex(3);
    field.box.push_back({lo[0], hi[0], lo[1], hi[1]});
    const size_t base = field.values.size();
    field.values.resize(base + kComponents * n * n);
    for (unsigned q = 0; q < q2.size(); ++q) {
      const auto sig = law.stress(eps[q][0][0], eps[q][1][1], eps[q][0][1]);
      const double s[kComponents] = {val[q][0], val[q][1], sig[0], sig[1], sig[2]};
      for (int c = 0; c < kComponents; ++c) field.values[base + c * n * n + q] = s[c];
    }
  }
}

void check_field(const CellField& f) {
  for (double v : f.values)
    if (!std::isfinite(v)) throw SolverError("FEM: the solution has non-finite values");
}

// K u = rhs by CHOLMOD's supernodal Cholesky (K is symmetric positive definite once the
// constraints are applied). The upper triangle of deal.II's CSR rows is the lower triangle in
// compressed columns, copied straight into Eigen's arrays (no triplets: on this machine fresh
// memory is expensive). The factor is kept for the refinement step.
class CholmodFactor {
 public:
  // `hint` says what a failure most likely is (the caller knows the body).
  CholmodFactor(const SparseMatrix<double>& K, const std::string& hint) {
    const SparsityPattern& sp = K.get_sparsity_pattern();
    const int n = static_cast<int>(K.m());
    Eigen::SparseMatrix<double> L(n, n);
    std::vector<int> outer(n + 1, 0);
    for (int r = 0; r < n; ++r) {
      int count = 0;
      for (auto it = sp.begin(r); it != sp.end(r); ++it)
        count += static_cast<int>(it->column()) >= r;
      outer[r + 1] = outer[r] + count;
    }
    L.resizeNonZeros(outer[n]);
    std::copy(outer.begin(), outer.end(), L.outerIndexPtr());
    std::vector<std::pair<int, double>> row;
    for (int r = 0; r < n; ++r) {
      row.clear();
      for (auto it = K.begin(r); it != K.end(r); ++it)
        if (static_cast<int>(it->column()) >= r) row.emplace_back(it->column(), it->value());
      std::sort(row.begin(), row.end());
      for (size_t k = 0; k < row.size(); ++k) {
        L.innerIndexPtr()[outer[r] + k] = row[k].first;
        L.valuePtr()[outer[r] + k] = row[k].second;
      }
    }
    // On one thread, as the DEM's factor (dem/spd_factor.cc says why: CHOLMOD's loops ask
    // for four threads whatever the machine has).
    if (omp_in_parallel()) {
      chol_.compute(L);
    } else {
#pragma omp teams num_teams(1) thread_limit(1)
      chol_.compute(L);
    }
    if (chol_.info() != Eigen::Success)
      throw SolverError("FEM: CHOLMOD Cholesky failed: the stiffness is not positive definite in "
                        "floating point. The supports hold every rigid-body mode (checked when "
                        "the scene was read), so this is round-off, not a mechanism: " + hint);
  }
  void solve(const Vector<double>& b, Vector<double>& x) const {
    const int n = static_cast<int>(b.size());
    Eigen::Map<const Eigen::VectorXd> bb(b.begin(), n);
    Eigen::Map<Eigen::VectorXd>(x.begin(), n) = chol_.solve(bb);
  }

 private:
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> chol_;
};

// A direct solve judged by its backward error. After x = K^-1 f, one step of iterative
// refinement (r = f - K x, x += K^-1 r with the same factor), then the normwise backward error
//   eta = |f - K x| / (|K| |x| + |f|)      (infinity norms; Rigal and Gaches),
// the smallest relative perturbation of K and f for which x is the exact solution. A
// backward-stable factorisation of a positive definite K gives eta of a few unit round-offs
// (1.1e-16) whatever K's condition number; slender beams (L/h = 200, cond(K) ~ 1e11) included,
// whose relative residual |r| / |f| can still be 1e-8 because |K| |x| >> |f|. It is refused
// only beyond 1e-10, a million round-offs: what a breakdown (a pivot lost to cancellation, an
// indefinite K, a NaN) gives, not what a working solve gives. The constrained rows are part of
// the system solved (their diagonal and zero right-hand side), so they count.
constexpr double kBackwardErrorLimit = 1e-10;

// The 2-norm condition number of K (symmetric positive definite), estimated as
// |K|_inf / lambda_min with lambda_min from inverse iteration on the factor, started from the
// solution (a beam's load excites its lowest modes, so a few steps converge): the Rayleigh
// quotient bounds lambda_min from above and |K|_inf bounds lambda_max, so with the iteration
// converged the estimate is an upper bound of cond_2(K). It sets the round-off a level's values
// carry: K is assembled in floating point (entries off by about eps |K|), and a relative
// perturbation eps of K moves x by up to cond(K) eps, whichever solver then factors it.
template <class Solve>
double condition_estimate(const SparseMatrix<double>& K, const Vector<double>& x0,
                          const Solve& direct) {
  Vector<double> v(x0), w(x0.size());
  if (!(v.l2_norm() > 0)) v = 1.0;
  v /= v.l2_norm();
  double lambda = INFINITY;
  for (int it = 0; it < 6; ++it) {
    direct(v, w);               // w = K^-1 v
    const double vw = v * w, ww = w * w;
    if (!(ww > 0) || !(vw > 0)) break;
    lambda = vw / ww;           // Rayleigh quotient of w: w^T K w / w^T w = w^T v / w^T w
    w /= std::sqrt(ww);
    v = w;
  }
  return std::isfinite(lambda) && lambda > 0 ? K.linfty_norm() / lambda : NAN;
}

template <class Solve>
void solve_and_refine(const SparseMatrix<double>& K, const Vector<double>& f, Vector<double>& x,
                      const Solve& direct, const std::string& name, double& eta,
                      double& change) {
  direct(f, x);
  Vector<double> r(f.size()), dx(f.size());
  K.vmult(r, x);
  r.sadd(-1.0, 1.0, f);  // r = f - K x
  direct(r, dx);
  x += dx;
  K.vmult(r, x);
  r.sadd(-1.0, 1.0, f);
  const double xn = x.linfty_norm(), denom = K.linfty_norm() * xn + f.linfty_norm();
  eta = denom > 0 ? r.linfty_norm() / denom : (r.linfty_norm() > 0 ? INFINITY : 0.0);
  change = xn > 0 ? dx.linfty_norm() / xn : 0.0;
  if (!std::isfinite(xn)) eta = INFINITY;
  if (!(eta <= kBackwardErrorLimit)) {
    std::ostringstream s;
    s << "FEM: " << name << " solve left a backward error |f - K x| / (|K| |x| + |f|) = " << eta
      << " after one refinement step (refused above " << kBackwardErrorLimit
      << ", a million round-offs)";
    throw SolverError(s.str());
  }
}

}  // namespace

// -------------------------------------------------------------------------------------------
// The solver.

struct Solver::Impl {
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

  Impl(const Scene& s, const SolveOptions& o)
      : scene(s),
        opt(o),
        lame_c{lame(s.material.young, s.material.poisson, o.plane_strain), s.material.stiffness},
        fe(FE_Q<dim>(o.degree), dim) {
    parallel = world_size() > 1;
    if (parallel) {
      ptria = std::make_unique<parallel::distributed::Triangulation<dim>>(MPI_COMM_WORLD);
      make_base_mesh(*ptria, s);
    } else {
      tria = std::make_unique<Triangulation<dim>>();
      make_base_mesh(*tria, s);
    }
  }

  Triangulation<dim>& mesh() { return parallel ? *ptria : *tria; }

  template <class DH>
  void make_constraints(const DH& dh, AffineConstraints<double>& c) {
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
  std::vector<types::global_dof_index> bearing_masters;
  template <class DH>
  void add_bearings(const DH& dh, AffineConstraints<double>& c) {
    bearing_masters.clear();
    if (scene.bearings.empty()) return;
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
    for (const ConstraintLine& l : bearing_constraints(scene, all)) {
      for (const auto& e : l.entries) bearing_masters.push_back(e.first);
      if (!c.can_store_line(l.slave) || c.is_constrained(l.slave)) continue;
      c.add_line(l.slave);
      for (const auto& [m, w] : l.entries) c.add_entry(l.slave, m, w);
    }
  }

  // Displacement as a vector field and the stresses of StressPostprocessor, patches of the
  // element degree (so ParaView sees the Q_p field, not its vertex values).
  template <class Vec>
  void fill_data_out(DataOut<dim>& out, const DoFHandler<dim>& dh, const Vec& u,
                     StressPostprocessor& post) {
    out.attach_dof_handler(dh);
    std::vector<DataComponentInterpretation::DataComponentInterpretation> interp(
        dim, DataComponentInterpretation::component_is_part_of_vector);
    out.add_data_vector(u, std::vector<std::string>(dim, "displacement_m"),
                        DataOut<dim>::type_dof_data, interp);
    out.add_data_vector(u, post);
    out.build_patches(fe.degree);
    // No date in the file header: the same scene gives byte-identical files (tests compare
    // outputs of two runs).
    DataOutBase::VtkFlags flags;
    flags.print_date_and_time = false;
    // zlib's fastest level, not deal.II's default (its best compression): compressing the Q3
    // fixed beam's final level took a third of the whole FEM run (`perf`: libz 35 %), for files
    // that best compression makes only a little smaller (README, "Performance").
    flags.compression_level = DataOutBase::VtkFlags::best_speed;
    out.set_flags(flags);
  }

  std::vector<std::string> output(const DoFHandler<dim>& dh, const Vector<double>& u,
                                  std::string path = "") {
    if (path.empty()) path = opt.vtu_path;
    DataOut<dim> out;
    StressPostprocessor post(lame_c);  // must outlive build_patches
    fill_data_out(out, dh, u, post);
    write_atomically(path, [&](std::ostream& f) { out.write_vtu(f); });
    return {path};
  }

  LevelSolution solve_serial() {
    const auto t0 = std::chrono::steady_clock::now();
    last_dh.reset();
    last_dh = std::make_unique<DoFHandler<dim>>(*tria);
    DoFHandler<dim>& dh = *last_dh;
    dh.distribute_dofs(fe);
    AffineConstraints<double> constraints;
    make_constraints(dh, constraints);
    DynamicSparsityPattern dsp(dh.n_dofs());
    DoFTools::make_sparsity_pattern(dh, dsp, constraints, false);
    SparsityPattern sp;
    sp.copy_from(dsp);
    SparseMatrix<double> K(sp);
    Vector<double> rhs(dh.n_dofs()), u(dh.n_dofs());
    LocalAssembler la(fe, lame_c, scene);
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto& cell : dh.active_cell_iterators()) {
      la.run(cell);
      cell->get_dof_indices(dofs);
      constraints.distribute_local_to_global(la.Ke, la.fe_rhs, dofs, K, rhs);
    }
    LevelSolution out;
    if (opt.direct_solver == "umfpack") {
      SparseDirectUMFPACK direct;
      try {
        direct.initialize(K);
      } catch (const std::exception& e) {
        throw SolverError(std::string("FEM: UMFPACK factorisation failed: ") + e.what());
      }
      solve_and_refine(
          K, rhs, u, [&](const Vector<double>& b, Vector<double>& x) { direct.vmult(x, b); },
          "UMFPACK (sparse LU)", out.backward_error, out.refinement_change);
      out.condition_estimate = condition_estimate(
          K, u, [&](const Vector<double>& b, Vector<double>& x) { direct.vmult(x, b); });
    } else {
      const Geometry& g = scene.geometry;
      const double aspect = std::max(g.width, g.height) / std::min(g.width, g.height);
      std::ostringstream hint;
      hint << "the body is " << aspect << " times longer than deep, and the stiffness's "
           << "condition number grows with the square of that and of the level's cells across "
           << "the depth (a lower fem.refinements, or a shorter body, helps)";
      const CholmodFactor chol(K, hint.str());
      const auto solve = [&](const Vector<double>& b, Vector<double>& x) { chol.solve(b, x); };
      solve_and_refine(K, rhs, u, solve, "CHOLMOD (supernodal Cholesky)", out.backward_error,
                       out.refinement_change);
      out.condition_estimate = condition_estimate(K, u, solve);
    }
    constraints.distribute(u);
    out.level = level;
    out.dofs = dh.n_dofs();
    out.cells = tria->n_active_cells();
    out.solver = opt.direct_solver;
    last_indicators.reinit(tria->n_active_cells());
    KellyErrorEstimator<dim>::estimate(dh, QGauss<dim - 1>(fe.degree + 1), {}, u,
                                       last_indicators);
    out.kelly_estimate = last_indicators.l2_norm();
    CellField field;
    extract(dh, fe, lame_c, u, field);
    check_field(field);
    last_u = u;
    if (!opt.vtu_path.empty()) output(dh, u);
    out.sampler = Sampler(std::move(field), scene.geometry.thickness);
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

  LevelSolution solve_parallel() {
    const auto t0 = std::chrono::steady_clock::now();
    MPI_Comm comm = MPI_COMM_WORLD;
    last_ug.reset();
    last_dh.reset();
    last_dh = std::make_unique<DoFHandler<dim>>(*ptria);
    DoFHandler<dim>& dh = *last_dh;
    dh.distribute_dofs(fe);
    const IndexSet owned = dh.locally_owned_dofs();
    IndexSet relevant;
    DoFTools::extract_locally_relevant_dofs(dh, relevant);
    AffineConstraints<double> constraints(relevant);
    make_constraints(dh, constraints);
    IndexSet rows = relevant;  // and the bearings' masters, which may live off this rank
    for (const auto d : bearing_masters) rows.add_index(d);
    rows.compress();
    DynamicSparsityPattern dsp(rows);
    DoFTools::make_sparsity_pattern(dh, dsp, constraints, false);
    SparsityTools::distribute_sparsity_pattern(dsp, owned, comm, rows);
    TrilinosWrappers::SparseMatrix K;
    K.reinit(owned, owned, dsp, comm);
    TrilinosWrappers::MPI::Vector rhs(owned, comm), u(owned, comm);
    LocalAssembler la(fe, lame_c, scene);
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto& cell : dh.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      la.run(cell);
      cell->get_dof_indices(dofs);
      constraints.distribute_local_to_global(la.Ke, la.fe_rhs, dofs, K, rhs);
    }
    K.compress(VectorOperation::add);
    rhs.compress(VectorOperation::add);

    TrilinosWrappers::PreconditionAMG amg;
    TrilinosWrappers::PreconditionAMG::AdditionalData data;
    data.elliptic = true;
    data.higher_order_elements = fe.degree > 1;
    data.smoother_sweeps = 2;
    data.aggregation_threshold = 0.02;
    std::vector<std::vector<bool>> modes;
    DoFTools::extract_constant_modes(dh, ComponentMask(), modes);
    data.constant_modes = modes;
    amg.initialize(K, data);
    // Tight enough that 2 ranks reproduce the serial direct solve to 1e-8 relative. deal.II's
    // CG (AztecOO's gives up with "loss of precision" near round-off).
    SolverControl control(20000, 1e-13 * rhs.l2_norm());
    SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
    try {
      cg.solve(K, u, rhs, amg);
    } catch (const SolverControl::NoConvergence& e) {
      std::ostringstream s;
      s << "FEM: CG + AMG did not converge in " << e.last_step
        << " iterations: relative residual " << e.last_residual / rhs.l2_norm()
        << " (asked 1e-13)";
      throw SolverError(s.str());
    } catch (const std::exception& e) {
      throw SolverError(std::string("FEM: CG + AMG failed: ") + e.what());
    }
    constraints.distribute(u);
    TrilinosWrappers::MPI::Vector ug(owned, relevant, comm);
    ug = u;

    LevelSolution out;
    out.level = level;
    out.dofs = dh.n_dofs();
    out.cells = ptria->n_global_active_cells();
    out.ranks = Utilities::MPI::n_mpi_processes(comm);
    out.solver = "cg+amg";
    out.iterations = control.last_step();
    last_indicators.reinit(ptria->n_active_cells());
    KellyErrorEstimator<dim>::estimate(dh, QGauss<dim - 1>(fe.degree + 1), {}, ug,
                                       last_indicators);
    double local = 0;
    for (const auto& cell : dh.active_cell_iterators())
      if (cell->is_locally_owned())
        local += std::pow(last_indicators[cell->active_cell_index()], 2);
    out.kelly_estimate = std::sqrt(Utilities::MPI::sum(local, comm));

    CellField mine;
    extract(dh, fe, lame_c, ug, mine);
    // Every rank gets the whole field, so every question can be asked anywhere.
    const auto boxes = Utilities::MPI::all_gather(comm, mine.box);
    const auto values = Utilities::MPI::all_gather(comm, mine.values);
    CellField field;
    field.degree = mine.degree;
    field.nodes = mine.nodes;
    for (size_t r = 0; r < boxes.size(); ++r) {
      field.box.insert(field.box.end(), boxes[r].begin(), boxes[r].end());
      field.values.insert(field.values.end(), values[r].begin(), values[r].end());
    }
    check_field(field);
    last_ug = std::make_unique<TrilinosWrappers::MPI::Vector>(ug);
    if (!opt.vtu_path.empty()) output_parallel(dh, ug);
    out.sampler = Sampler(std::move(field), scene.geometry.thickness);
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

  std::vector<std::string> output_parallel(const DoFHandler<dim>& dh,
                                           const TrilinosWrappers::MPI::Vector& u,
                                           std::string path = "") {
    if (path.empty()) path = opt.vtu_path;
    MPI_Comm comm = MPI_COMM_WORLD;
    DataOut<dim> out;
    StressPostprocessor post(lame_c);  // must outlive build_patches
    fill_data_out(out, dh, u, post);
    const fs::path target(path);
    std::vector<std::string> files;
    const std::string stem = target.stem().string();
    const int rank = Utilities::MPI::this_mpi_process(comm);
    const int size = Utilities::MPI::n_mpi_processes(comm);
    const std::string piece = (target.parent_path() / (stem + "_" + std::to_string(rank) + ".vtu"))
                                  .string();
    write_atomically(piece, [&](std::ostream& f) { out.write_vtu(f); });
    files.push_back(piece);
    MPI_Barrier(comm);
    if (rank == 0) {
      std::vector<std::string> names;
      for (int r = 0; r < size; ++r) names.push_back(stem + "_" + std::to_string(r) + ".vtu");
      const std::string pvtu = (target.parent_path() / (stem + ".pvtu")).string();
      write_atomically(pvtu, [&](std::ostream& f) { out.write_pvtu_record(f, names); });
      files.push_back(pvtu);
    }
    return files;
  }

  void refine() {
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
};

namespace {
// deal.II's task pool runs on one thread in every process. With two threads the element
// stiffness came out different in the last bit (entries that are zero in exact arithmetic
// took different round-off, 1e-18 relative; every metric moved at 1e-14): results would depend
// on the machine's core count. The pool bought nothing measurable here (assembly is a serial
// loop, CHOLMOD and UMFPACK run on serial BLAS; fixed beam 50k DOFs: 1.23 s on either count),
// and the FEM's parallelism is MPI ranks, which MPI_InitFinalize already keeps at one thread.
// The solve counter lives here, in libbbm_fem.so, not in the deal.II-free cache.cc: that file is
// linked into the bbm executable too, and a counter there would be a second, never-counted copy.
std::atomic<long> g_solves{0};

void pin_task_pool() {
  static const bool once = [] {
    MultithreadInfo::set_thread_limit(1);
    return true;
  }();
  (void)once;
}
}  // namespace

Solver::Solver(const Scene& s, const SolveOptions& o) {
  pin_task_pool();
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
  if (!mpi_active()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int MpiSession::size() { return world_size(); }

// -------------------------------------------------------------------------------------------
// Manufactured solution.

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
  pin_task_pool();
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

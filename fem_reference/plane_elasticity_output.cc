// Plane elasticity with deal.II: what a solved level hands on. The Kelly indicators (the
// adaptive marking and LevelSolution::kelly_estimate), the CellField the sampler works on, and
// the .vtu files ParaView reads (one piece per rank and a .pvtu under MPI).
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/utilities.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/error_estimator.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "cases/files.h"
#include "fem_reference/fem.h"
#include "fem_reference/plane_elasticity_internal.h"

namespace bbm::fem {

namespace fs = std::filesystem;

namespace {

using internal::Law;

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

// Displacement as a vector field and the stresses of StressPostprocessor, patches of the
// element degree (so ParaView sees the Q_p field, not its vertex values).
template <class Vec>
void fill_data_out(DataOut<dim>& out, const DoFHandler<dim>& dh, const Vec& u,
                   StressPostprocessor& post, unsigned degree) {
  out.attach_dof_handler(dh);
  std::vector<DataComponentInterpretation::DataComponentInterpretation> interp(
      dim, DataComponentInterpretation::component_is_part_of_vector);
  out.add_data_vector(u, std::vector<std::string>(dim, "displacement_m"),
                      DataOut<dim>::type_dof_data, interp);
  out.add_data_vector(u, post);
  out.build_patches(degree);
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

}  // namespace

// -------------------------------------------------------------------------------------------
// Serial.

double Solver::Impl::estimate_serial(const DoFHandler<dim>& dh, const Vector<double>& u) {
  last_indicators.reinit(tria->n_active_cells());
  KellyErrorEstimator<dim>::estimate(dh, QGauss<dim - 1>(fe.degree + 1), {}, u,
                                     last_indicators);
  return last_indicators.l2_norm();
}

CellField Solver::Impl::field_serial(const DoFHandler<dim>& dh, const Vector<double>& u) const {
  CellField field;
  extract(dh, fe, lame_c, u, field);
  check_field(field);
  return field;
}

std::vector<std::string> Solver::Impl::output(const DoFHandler<dim>& dh, const Vector<double>& u,
                                              std::string path) {
  if (path.empty()) path = opt.vtu_path;
  DataOut<dim> out;
  StressPostprocessor post(lame_c);  // must outlive build_patches
  fill_data_out(out, dh, u, post, fe.degree);
  write_atomically(path, [&](std::ostream& f) { out.write_vtu(f); });
  return {path};
}

// -------------------------------------------------------------------------------------------
// MPI.

double Solver::Impl::estimate_distributed(const DoFHandler<dim>& dh,
                                          const TrilinosWrappers::MPI::Vector& u) {
  MPI_Comm comm = MPI_COMM_WORLD;
  last_indicators.reinit(ptria->n_active_cells());
  KellyErrorEstimator<dim>::estimate(dh, QGauss<dim - 1>(fe.degree + 1), {}, u,
                                     last_indicators);
  double local = 0;
  for (const auto& cell : dh.active_cell_iterators())
    if (cell->is_locally_owned())
      local += std::pow(last_indicators[cell->active_cell_index()], 2);
  return std::sqrt(Utilities::MPI::sum(local, comm));
}

CellField Solver::Impl::field_distributed(const DoFHandler<dim>& dh,
                                          const TrilinosWrappers::MPI::Vector& u) const {
  MPI_Comm comm = MPI_COMM_WORLD;
  CellField mine;
  extract(dh, fe, lame_c, u, mine);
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
  return field;
}

std::vector<std::string> Solver::Impl::output_parallel(const DoFHandler<dim>& dh,
                                                       const TrilinosWrappers::MPI::Vector& u,
                                                       std::string path) {
  if (path.empty()) path = opt.vtu_path;
  MPI_Comm comm = MPI_COMM_WORLD;
  DataOut<dim> out;
  StressPostprocessor post(lame_c);  // must outlive build_patches
  fill_data_out(out, dh, u, post, fe.degree);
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

}  // namespace bbm::fem

#include "dem/vtk_output.h"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkObject.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace bbm::dem {

namespace {

vtkNew<vtkDoubleArray> array(const char* name, int components, vtkIdType n) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(n);
  return a;
}

void check_finite(const double* v, size_t n, const std::string& what, const std::string& path) {
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(v[k]))
      throw SolverError(path + ": refusing to write non-finite " + what + " values");
}

std::string temp_name(const std::string& path) {
  // Keep the extension: VTK's writers do not care, but a crash leaves an obvious .tmp file.
  return path + ".tmp." + std::to_string(::getpid());
}

void commit(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(path, "", "cannot move the output file into place (" + ec.message() + ")");
  }
}

}  // namespace

void write_vtp(const std::string& path, const Model& m, const Result& r,
               const Eigen::VectorXd& velocity) {
  const Particles& p = m.particles;
  const vtkIdType n = p.size(), nb = r.bond_count;
  check_finite(r.u.data(), r.u.size(), "displacement", path);
  for (const auto* v : {&r.stress.xx, &r.stress.yy, &r.stress.xy, &r.stress.yx, &r.bonds.N,
                        &r.bonds.V, &r.bonds.sigma_max, &r.bonds.tau})
    check_finite(v->data(), v->size(), "stress", path);
  if (velocity.size()) check_finite(velocity.data(), velocity.size(), "velocity", path);

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  for (vtkIdType k = 0; k < n; ++k) points->SetPoint(k, p.x[k], p.y[k], 0.0);
  vtkNew<vtkCellArray> lines;
  for (vtkIdType b = 0; b < nb; ++b) {
    const vtkIdType ids[2] = {m.bonds.i[b], m.bonds.j[b]};
    lines->InsertNextCell(2, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);

  auto radius = array("radius", 1, n), disp = array("displacement", 3, n),
       rot = array("rotation", 1, n), vel = array("velocity", 3, n),
       sxx = array("sigma_xx", 1, n), syy = array("sigma_yy", 1, n), txy = array("tau_xy", 1, n),
       vm = array("von_mises", 1, n);
  for (vtkIdType k = 0; k < n; ++k) {
    radius->SetValue(k, p.r[k]);
    const double d[3] = {r.u[3 * k], r.u[3 * k + 1], 0.0};
    disp->SetTuple(k, d);
    rot->SetValue(k, r.u[3 * k + 2]);
    const double vv[3] = {velocity.size() ? velocity[3 * k] : 0.0,
                          velocity.size() ? velocity[3 * k + 1] : 0.0, 0.0};
    vel->SetTuple(k, vv);
    const double a = r.stress.xx[k], b = r.stress.yy[k], t = r.stress.txy(k);
    sxx->SetValue(k, a);
    syy->SetValue(k, b);
    txy->SetValue(k, t);
    vm->SetValue(k, std::sqrt(a * a - a * b + b * b + 3.0 * t * t));  // plane stress
  }
  for (auto* a : {radius.Get(), disp.Get(), rot.Get(), vel.Get(), sxx.Get(), syy.Get(), txy.Get(),
                  vm.Get()})
    poly->GetPointData()->AddArray(a);
  poly->GetPointData()->SetActiveScalars("radius");

  auto N = array("N", 1, nb), V = array("V", 1, nb), M = array("M", 1, nb),
       smax = array("sigma_max", 1, nb), smin = array("sigma_min", 1, nb),
       tau = array("tau", 1, nb);
  vtkNew<vtkIntArray> broken;
  broken->SetName("broken");
  broken->SetNumberOfTuples(nb);
  for (vtkIdType b = 0; b < nb; ++b) {
    N->SetValue(b, r.bonds.N[b]);
    V->SetValue(b, r.bonds.V[b]);
    const double mi = r.bonds.Mi[b], mj = r.bonds.Mj[b];
    M->SetValue(b, std::abs(mi) >= std::abs(mj) ? mi : mj);
    smax->SetValue(b, r.bonds.sigma_max[b]);
    smin->SetValue(b, r.bonds.sigma_min[b]);
    tau->SetValue(b, r.bonds.tau[b]);
    broken->SetValue(b, r.bonds.broken[b]);
  }
  for (auto* a : {N.Get(), V.Get(), M.Get(), smax.Get(), smin.Get(), tau.Get()})
    poly->GetCellData()->AddArray(a);
  poly->GetCellData()->AddArray(broken);

  const std::string tmp = temp_name(path);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  // VTK prints its own multi-line errors to stderr; ours is the one line the CLI shows.
  vtkObject::GlobalWarningDisplayOff();
  if (writer->Write() != 1 || writer->GetErrorCode() != 0) {
    std::remove(tmp.c_str());
    throw InputError(path, "", "cannot write the VTK file");
  }
  commit(tmp, path);
}

void write_pvd(const std::string& path,
               const std::vector<std::pair<double, std::string>>& frames) {
  const std::string tmp = temp_name(path);
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(path, "", "cannot write the collection file");
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "  <Collection>\n";
    out.precision(12);
    for (const auto& [t, file] : frames)
      out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << file
          << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
    if (!out) throw InputError(path, "", "writing the collection file failed");
  }
  commit(tmp, path);
}

}  // namespace bbm::dem

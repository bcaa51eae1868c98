// VTK XML output written directly (the format of VTK's file-formats document: a PolyData piece,
// arrays appended raw after the XML with a UInt64 byte count each), so the suite links no VTK
// library and builds beside any ParaView (see README, "ParaView").
#include "dem/vtk_output.h"

#include "cases/files.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace bbm::dem {

namespace {

void check_finite(const double* v, size_t n, const std::string& what, const std::string& path) {
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(v[k]))
      throw SolverError(path + ": refusing to write non-finite " + what + " values");
}

// The XML head (with each array's offset into the appended block) and the appended bytes.
class Appended {
 public:
  template <class T>
  void array(std::ostringstream& xml, const char* type, const std::string& name, int components,
             const std::vector<T>& v, const char* indent) {
    xml << indent << "<DataArray type=\"" << type << "\" Name=\"" << name
        << "\" NumberOfComponents=\"" << components << "\" format=\"appended\" offset=\""
        << data_.size() << "\"/>\n";
    const uint64_t bytes = v.size() * sizeof(T);
    put(&bytes, sizeof bytes);
    put(v.data(), bytes);
  }
  const std::string& data() const { return data_; }

 private:
  void put(const void* p, size_t n) { data_.append(static_cast<const char*>(p), n); }
  std::string data_;
};

// The point data of the particles: centres, radii, displacement and rotation, velocity, the
// eq. (10) stress and its von Mises value.
struct PointArrays {
  std::vector<double> pts, radius, disp, rot, vel, sxx, syy, txy, vm;
};
PointArrays point_arrays(const Model& m, const Result& r, const Eigen::VectorXd& velocity) {
  const Particles& p = m.particles;
  const size_t n = p.size();
  PointArrays pa;
  std::vector<double> &pts = pa.pts, &radius = pa.radius, &disp = pa.disp, &rot = pa.rot,
                      &vel = pa.vel, &sxx = pa.sxx, &syy = pa.syy, &txy = pa.txy, &vm = pa.vm;
  pts.resize(3 * n);
  radius.resize(n);
  disp.resize(3 * n);
  rot.resize(n);
  vel.assign(3 * n, 0.0);
  for (auto* v : {&sxx, &syy, &txy, &vm}) v->resize(n);
  for (size_t k = 0; k < n; ++k) {
    pts[3 * k] = p.x[k];
    pts[3 * k + 1] = p.y[k];
    pts[3 * k + 2] = 0.0;
    radius[k] = p.r[k];
    disp[3 * k] = r.u[3 * k];
    disp[3 * k + 1] = r.u[3 * k + 1];
    disp[3 * k + 2] = 0.0;
    rot[k] = r.u[3 * k + 2];
    if (velocity.size()) {
      vel[3 * k] = velocity[3 * k];
      vel[3 * k + 1] = velocity[3 * k + 1];
    }
    const double a = r.stress.xx[k], b = r.stress.yy[k], t = r.stress.txy(k);
    sxx[k] = a;
    syy[k] = b;
    txy[k] = t;
    vm[k] = std::sqrt(a * a - a * b + b * b + 3.0 * t * t);  // plane stress
  }
  return pa;
}

// Cells: one vertex per particle (so ParaView shows particles without a Glyph), then one
// line per bond. Cell data has a value for every cell: the bond arrays are 0 on the particles'
// vertex cells, which `cell_kind` (0 particle, 1 bond) tells apart.
struct CellArrays {
  std::vector<int64_t> vconn, voff, lconn, loff;
  std::vector<double> N, V, M, smax, smin, tau;
  std::vector<int32_t> kind, broken;
};
CellArrays cell_arrays(const Model& m, const Result& r) {
  const size_t n = m.particles.size(), nb = r.bond_count, nc = n + nb;
  CellArrays a;
  a.vconn.resize(n);
  a.voff.resize(n);
  a.lconn.resize(2 * nb);
  a.loff.resize(nb);
  for (size_t k = 0; k < n; ++k) {
    a.vconn[k] = static_cast<int64_t>(k);
    a.voff[k] = static_cast<int64_t>(k + 1);
  }
  for (size_t b = 0; b < nb; ++b) {
    a.lconn[2 * b] = m.bonds.i[b];
    a.lconn[2 * b + 1] = m.bonds.j[b];
    a.loff[b] = static_cast<int64_t>(2 * b + 2);
  }
  for (auto* v : {&a.N, &a.V, &a.M, &a.smax, &a.smin, &a.tau}) v->assign(nc, 0.0);
  a.kind.assign(nc, 0);
  a.broken.assign(nc, 0);
  for (size_t b = 0; b < nb; ++b) {
    const size_t c = n + b;
    a.kind[c] = 1;
    a.N[c] = r.bonds.N[b];
    a.V[c] = r.bonds.V[b];
    const double mi = r.bonds.Mi[b], mj = r.bonds.Mj[b];
    a.M[c] = std::abs(mi) >= std::abs(mj) ? mi : mj;
    a.smax[c] = r.bonds.sigma_max[b];
    a.smin[c] = r.bonds.sigma_min[b];
    a.tau[c] = r.bonds.tau[b];
    a.broken[c] = r.bonds.broken[b];
  }
  return a;
}

}  // namespace

size_t vtp_bytes(long particles, long bonds) {
  // Appended data: 3 + 1 + 3 + 1 + 3 + 4 doubles per point, two Int64 per vertex cell, three
  // per line, 6 doubles and two Int32 per cell; 8 bytes of count per array; the XML head.
  return static_cast<size_t>(particles) * (15 * 8 + 16 + 6 * 8 + 8) +
         static_cast<size_t>(bonds) * (24 + 6 * 8 + 8) + 25 * 8 + 4096;
}

void write_vtp(const std::string& path, const Model& m, const Result& r,
               const Eigen::VectorXd& velocity) {
  const size_t n = m.particles.size(), nb = r.bond_count;
  check_finite(r.u.data(), r.u.size(), "displacement", path);
  for (const auto* v : {&r.stress.xx, &r.stress.yy, &r.stress.xy, &r.stress.yx, &r.bonds.N,
                        &r.bonds.V, &r.bonds.sigma_max, &r.bonds.tau})
    check_finite(v->data(), v->size(), "stress", path);
  if (velocity.size()) check_finite(velocity.data(), velocity.size(), "velocity", path);
  const PointArrays pa = point_arrays(m, r, velocity);
  const CellArrays ca = cell_arrays(m, r);

  std::ostringstream x;
  x.precision(17);
  Appended a;
  const char* in = "        ";
  x << "<?xml version=\"1.0\"?>\n"
       "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\">\n  <PolyData>\n"
    << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
    << "\" NumberOfLines=\"" << nb << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    << "      <PointData Scalars=\"sigma_xx_Pa\" Vectors=\"displacement_m\">\n";
  a.array(x, "Float64", "radius_m", 1, pa.radius, in);
  a.array(x, "Float64", "displacement_m", 3, pa.disp, in);
  a.array(x, "Float64", "rotation_rad", 1, pa.rot, in);
  a.array(x, "Float64", "velocity_m_s", 3, pa.vel, in);
  a.array(x, "Float64", "sigma_xx_Pa", 1, pa.sxx, in);
  a.array(x, "Float64", "sigma_yy_Pa", 1, pa.syy, in);
  a.array(x, "Float64", "tau_xy_Pa", 1, pa.txy, in);
  a.array(x, "Float64", "von_mises_Pa", 1, pa.vm, in);
  x << "      </PointData>\n      <CellData Scalars=\"cell_kind\">\n";
  a.array(x, "Int32", "cell_kind", 1, ca.kind, in);
  a.array(x, "Float64", "normal_force_N", 1, ca.N, in);
  a.array(x, "Float64", "shear_force_N", 1, ca.V, in);
  a.array(x, "Float64", "moment_Nm", 1, ca.M, in);
  a.array(x, "Float64", "bond_sigma_max_Pa", 1, ca.smax, in);
  a.array(x, "Float64", "bond_sigma_min_Pa", 1, ca.smin, in);
  a.array(x, "Float64", "bond_tau_Pa", 1, ca.tau, in);
  a.array(x, "Int32", "broken", 1, ca.broken, in);
  x << "      </CellData>\n      <Points>\n";
  a.array(x, "Float64", "Points", 3, pa.pts, in);
  x << "      </Points>\n      <Verts>\n";
  a.array(x, "Int64", "connectivity", 1, ca.vconn, in);
  a.array(x, "Int64", "offsets", 1, ca.voff, in);
  x << "      </Verts>\n      <Lines>\n";
  a.array(x, "Int64", "connectivity", 1, ca.lconn, in);
  a.array(x, "Int64", "offsets", 1, ca.loff, in);
  x << "      </Lines>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";

  write_atomically(path, [&](std::ostream& out) {
    out << x.str();
    out.write(a.data().data(), static_cast<std::streamsize>(a.data().size()));
    out << "\n  </AppendedData>\n</VTKFile>\n";
  });
}

void write_pvd(const std::string& path,
               const std::vector<std::pair<double, std::string>>& frames) {
  write_atomically(path, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "  <Collection>\n";
    out.precision(12);
    for (const auto& [t, file] : frames)
      out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << file
          << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
  });
}

}  // namespace bbm::dem

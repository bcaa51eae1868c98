// VTK XML output written directly (the format of VTK's file-formats document: a PolyData piece,
// arrays appended raw after the XML with a UInt64 byte count each), so the suite links no VTK
// library and builds beside any ParaView (see README, "ParaView").
#include "dem/vtk_output.h"

#include <cmath>
#include <cstdint>
#include <sstream>

#include "dem/vtk_xml.h"
#include "dem/windows.h"

namespace bbm::dem {

namespace {

using vtk::Appended;
using vtk::check_finite;

// The points (centres, then each disc's corners) and their displacement: a corner moves with
// its disc, u + theta e_z x (corner - centre), so Warp By Vector moves the discs rigidly.
struct Geometry3 {
  std::vector<double> pts, disp;
};
Geometry3 points(const Model& m, const Result& r, const std::array<double, 2>& off, int sides) {
  const Particles& p = m.particles;
  const size_t n = p.size(), np = n * (1 + sides);
  Geometry3 g;
  g.pts.assign(3 * np, 0.0);
  g.disp.assign(3 * np, 0.0);
  auto put = [&](size_t q, double x, double y, double ux, double uy) {
    g.pts[3 * q] = x + off[0];
    g.pts[3 * q + 1] = y + off[1];
    g.disp[3 * q] = ux;
    g.disp[3 * q + 1] = uy;
  };
  for (size_t k = 0; k < n; ++k) {
    const double ux = r.u[3 * k], uy = r.u[3 * k + 1], th = r.u[3 * k + 2];
    put(k, p.x[k], p.y[k], ux, uy);
    for (int c = 0; c < sides; ++c) {
      const double a = 2.0 * M_PI * c / sides;
      const double dx = p.r[k] * std::cos(a), dy = p.r[k] * std::sin(a);
      put(n + k * sides + c, p.x[k] + dx, p.y[k] + dy, ux - th * dy, uy + th * dx);
    }
  }
  return g;
}

// The particles' polygons through their corners and the bonds' lines between the centres.
struct Topology {
  std::vector<int64_t> pconn, poff, lconn, loff;
};
Topology topology(const Model& m, const Result& r, int sides) {
  const size_t n = m.particles.size(), nb = r.bond_count;
  const size_t per = sides;
  Topology t;
  t.pconn.resize(n * per);
  t.poff.resize(n);
  for (size_t k = 0; k < n; ++k) {
    for (size_t c = 0; c < per; ++c)
      t.pconn[k * per + c] = static_cast<int64_t>(n + k * per + c);
    t.poff[k] = static_cast<int64_t>((k + 1) * per);
  }
  t.lconn.resize(2 * nb);
  t.loff.resize(nb);
  for (size_t b = 0; b < nb; ++b) {
    t.lconn[2 * b] = m.bonds.i[b];
    t.lconn[2 * b + 1] = m.bonds.j[b];
    t.loff[b] = static_cast<int64_t>(2 * b + 2);
  }
  return t;
}

double von_mises(double a, double b, double t) {  // plane stress
  return std::sqrt(a * a - a * b + b * b + 3.0 * t * t);
}

// VTK numbers a PolyData's cells verts, lines, polys: the bonds' lines come first (cells 0 to
// nb - 1), then the particles' polygons (cell nb + k is particle k). A cell array of the
// particles is NaN on the bonds' cells (it does not describe a bond).
struct ParticleCells {
  size_t n, nb;
  std::vector<double> make(int components) const {
    return std::vector<double>((n + nb) * components, NAN);
  }
  size_t at(size_t k) const { return nb + k; }
};

// The three stresses of each particle as cell arrays: the window stress the report compares
// (sigma_*_Pa), the particle's own consistent stress (sigma_*_particle_Pa) and eq. (10)
// (sigma_*_eq10_Pa), each with its von Mises value; and window_centre. The default names carry
// the window stress, not the per-particle consistent stress the windows sum: that one reads
// about 2 lambda times the continuum's stress on the surface rows (their half cells carry
// full-depth bonds; dem/README.md, "Windows"), so its extremes are not the report's, while a
// window's are (the same windows: dem/windows.h).
void stress_arrays(const Model& m, const Result& r, const VtpExtras& e, const ParticleCells& pc,
                   Appended& a, std::ostringstream& x, const char* in) {
  const size_t n = pc.n;
  std::vector<std::array<double, 3>> ws = e.window_stress;
  const std::vector<Window> windows = comparison_windows(m);
  if (ws.empty() && r.consistent.xx.size() == n && !windows.empty())
    ws = window_stress(m, r.consistent, windows);
  const std::vector<int> of = particle_windows(m, windows);
  struct Field {
    const char* suffix;
    std::vector<double> xx, yy, xy, vm;
  };
  Field f[3] = {{"", pc.make(1), pc.make(1), pc.make(1), pc.make(1)},
                {"_particle", pc.make(1), pc.make(1), pc.make(1), pc.make(1)},
                {"_eq10", pc.make(1), pc.make(1), pc.make(1), pc.make(1)}};
  std::vector<double> centre = pc.make(1);
  auto set = [&](Field& g, size_t k, double s, double t, double u) {
    const size_t c = pc.at(k);
    g.xx[c] = s;
    g.yy[c] = t;
    g.xy[c] = u;
    g.vm[c] = von_mises(s, t, u);
  };
  for (size_t k = 0; k < n; ++k) {
    const int w = of[k];
    if (w >= 0 && static_cast<size_t>(w) < ws.size()) {
      set(f[0], k, ws[w][0], ws[w][1], ws[w][2]);
      centre[pc.at(k)] = windows[w].centre;
    } else {
      centre[pc.at(k)] = -1;
    }
    if (r.consistent.xx.size() == n)
      set(f[1], k, r.consistent.xx[k], r.consistent.yy[k], r.consistent.txy(k));
    set(f[2], k, r.stress.xx[k], r.stress.yy[k], r.stress.txy(k));
  }
  for (const Field& g : f) {
    const std::string s = g.suffix;
    a.array(x, "Float64", "sigma_xx" + s + "_Pa", 1, g.xx, in);
    a.array(x, "Float64", "sigma_yy" + s + "_Pa", 1, g.yy, in);
    a.array(x, "Float64", "tau_xy" + s + "_Pa", 1, g.xy, in);
    a.array(x, "Float64", "von_mises" + s + "_Pa", 1, g.vm, in);
  }
  a.array(x, "Float64", "window_centre", 1, centre, in);
}

// The particles' other cell arrays: radius, rotation, velocity, and the caller's.
void particle_arrays(const Model& m, const Result& r, const Eigen::VectorXd& velocity,
                     const VtpExtras& e, const ParticleCells& pc, Appended& a,
                     std::ostringstream& x, const char* in) {
  std::vector<double> radius = pc.make(1), rot = pc.make(1), vel = pc.make(3);
  for (size_t k = 0; k < pc.n; ++k) {
    const size_t c = pc.at(k);
    radius[c] = m.particles.r[k];
    rot[c] = r.u[3 * k + 2];
    vel[3 * c] = velocity.size() ? velocity[3 * k] : 0.0;
    vel[3 * c + 1] = velocity.size() ? velocity[3 * k + 1] : 0.0;
    vel[3 * c + 2] = 0.0;
  }
  a.array(x, "Float64", "radius_m", 1, radius, in);
  a.array(x, "Float64", "rotation_rad", 1, rot, in);
  a.array(x, "Float64", "velocity_m_s", 3, vel, in);
  for (const VtpArray& v : e.particle) {
    if (v.values.size() != pc.n * v.components)
      throw SolverError("VTK: array " + v.name + " has " + std::to_string(v.values.size()) +
                        " values, not " + std::to_string(v.components) + " per particle");
    std::vector<double> c = pc.make(v.components);
    std::copy(v.values.begin(), v.values.end(), c.begin() + pc.nb * v.components);
    a.array(x, "Float64", v.name, v.components, c, in);
  }
}

// The bonds' cell arrays (0 on the particles' cells) and cell_kind (1 a bond, 0 a particle).
void bond_arrays(const Result& r, const ParticleCells& pc, Appended& a, std::ostringstream& x,
                 const char* in) {
  const size_t nc = pc.n + pc.nb;
  std::vector<double> N(nc, 0.0), V(nc, 0.0), M(nc, 0.0), smax(nc, 0.0), smin(nc, 0.0),
      tau(nc, 0.0);
  std::vector<int32_t> kind(nc, 0), broken(nc, 0);
  for (size_t b = 0; b < pc.nb; ++b) {
    const size_t c = b;
    kind[c] = 1;
    N[c] = r.bonds.N[b];
    V[c] = r.bonds.V[b];
    const double mi = r.bonds.Mi[b], mj = r.bonds.Mj[b];
    M[c] = std::abs(mi) >= std::abs(mj) ? mi : mj;
    smax[c] = r.bonds.sigma_max[b];
    smin[c] = r.bonds.sigma_min[b];
    tau[c] = r.bonds.tau[b];
    broken[c] = r.bonds.broken[b];
  }
  a.array(x, "Int32", "cell_kind", 1, kind, in);
  a.array(x, "Float64", "normal_force_N", 1, N, in);
  a.array(x, "Float64", "shear_force_N", 1, V, in);
  a.array(x, "Float64", "moment_Nm", 1, M, in);
  a.array(x, "Float64", "bond_sigma_max_Pa", 1, smax, in);
  a.array(x, "Float64", "bond_sigma_min_Pa", 1, smin, in);
  a.array(x, "Float64", "bond_tau_Pa", 1, tau, in);
  a.array(x, "Int32", "broken", 1, broken, in);
}

void field_data(const VtpExtras& e, Appended& a, std::ostringstream& x) {
  const char* in = "      ";
  x << "    <FieldData>\n";
  Appended::text(x, "stress",
                 "sigma_xx_Pa, sigma_yy_Pa, tau_xy_Pa: the consistent particle stress "
                 "coarse-grained over the window (two primitive cells each way) that stands for "
                 "the particle, the stress the report compares (dem/README.md, Windows); "
                 "*_particle_Pa: the particle's own consistent stress; *_eq10_Pa: eq. (10) as "
                 "printed",
                 in);
  for (const auto& [name, value] : e.notes) Appended::text(x, name, value, in);
  const std::vector<double> offset{e.offset[0], e.offset[1], 0.0};
  a.array(x, "Float64", "offset_m", 3, offset, in, true);
  x << "    </FieldData>\n";
}

}  // namespace

int disc_sides(long particles) { return particles <= kDiscParticlesUpTo ? kDiscSides : 6; }

size_t vtp_bytes(long particles, long bonds, long extra_doubles) {
  // Appended data per particle: its centre and displacement (6 doubles), its polygon's corners
  // (6 doubles and an Int64 of connectivity each) and offset; per cell (particle or bond) the
  // particles' 18 + extra doubles (NaN on a bond's), the bonds' 6 doubles and 2 Int32; per
  // bond its line (3 Int64); 8 bytes of count per array; the XML head and field data.
  const size_t sides = disc_sides(particles);
  const size_t cells = static_cast<size_t>(particles + bonds);
  const size_t cell_bytes = (18 + static_cast<size_t>(extra_doubles)) * 8 + 6 * 8 + 2 * 4;
  return static_cast<size_t>(particles) * (6 * 8 + sides * (6 * 8 + 8) + 8) +
         cells * cell_bytes + static_cast<size_t>(bonds) * 24 + (40 + extra_doubles) * 8 +
         4096 + 2048;
}

void write_vtp(const std::string& path, const Model& m, const Result& r,
               const Eigen::VectorXd& velocity, const VtpExtras& extras) {
  const size_t n = m.particles.size(), nb = r.bond_count;
  check_finite(r.u.data(), r.u.size(), "displacement", path);
  for (const auto* v : {&r.stress.xx, &r.stress.yy, &r.stress.xy, &r.stress.yx, &r.bonds.N,
                        &r.bonds.V, &r.bonds.sigma_max, &r.bonds.tau})
    check_finite(v->data(), v->size(), "stress", path);
  if (velocity.size()) check_finite(velocity.data(), velocity.size(), "velocity", path);
  const int sides = disc_sides(static_cast<long>(n));
  const Geometry3 g = points(m, r, extras.offset, sides);
  const Topology t = topology(m, r, sides);
  const ParticleCells pc{n, nb};

  std::ostringstream x;
  x.precision(17);
  Appended a;
  const char* in = "        ";
  vtk::head(x);
  field_data(extras, a, x);
  x << "    <Piece NumberOfPoints=\"" << g.pts.size() / 3 << "\" NumberOfVerts=\"0\" "
    << "NumberOfLines=\"" << nb << "\" NumberOfStrips=\"0\" NumberOfPolys=\"" << n << "\">\n"
    << "      <PointData Vectors=\"displacement_m\">\n";
  a.array(x, "Float64", "displacement_m", 3, g.disp, in);
  x << "      </PointData>\n      <CellData Scalars=\"sigma_xx_Pa\">\n";
  stress_arrays(m, r, extras, pc, a, x, in);
  particle_arrays(m, r, velocity, extras, pc, a, x, in);
  bond_arrays(r, pc, a, x, in);
  x << "      </CellData>\n      <Points>\n";
  a.array(x, "Float64", "Points", 3, g.pts, in);
  x << "      </Points>\n      <Lines>\n";
  a.array(x, "Int64", "connectivity", 1, t.lconn, in);
  a.array(x, "Int64", "offsets", 1, t.loff, in);
  x << "      </Lines>\n      <Polys>\n";
  a.array(x, "Int64", "connectivity", 1, t.pconn, in);
  a.array(x, "Int64", "offsets", 1, t.poff, in);
  x << "      </Polys>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
  vtk::write(path, x, a);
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

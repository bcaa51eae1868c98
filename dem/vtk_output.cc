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

// What the arrays are made from when the file is written (vtk_xml.h, Appended): the run, the
// window stress, and which window stands for each particle.
struct Source {
  const Model& m;
  const Result& r;
  const Eigen::VectorXd& velocity;
  const VtpExtras& e;
  int sides;
  size_t n, nb;
  std::vector<Window> windows;
  std::vector<std::array<double, 3>> ws;  // per window
  std::vector<int> of;                    // particle -> window (-1: none)
  // A particle's cell: VTK numbers a PolyData's cells verts, lines, polys, so the bonds' lines
  // come first (cells 0 to nb - 1), then the particles' polygons (cell nb + k is particle k).
  size_t at(size_t k) const { return nb + k; }
  size_t points() const { return n * (1 + sides); }
  // A cell array of the particles: NaN on every bond's cell (it does not describe a bond).
  std::vector<double> cells(int components = 1) const {
    return std::vector<double>((n + nb) * components, NAN);
  }
};

// The points: the centres (point k is particle k), then each disc's corners in turn, plus the
// offset; and their displacement: a corner moves with its disc, u + theta e_z x (corner -
// centre), so Warp By Vector moves the discs rigidly.
std::vector<double> point_values(const Source& S, bool displacement) {
  const Particles& p = S.m.particles;
  std::vector<double> v(3 * S.points(), 0.0);
  const auto& off = S.e.offset;
  auto put = [&](size_t q, double x, double y, double ux, double uy) {
    v[3 * q] = displacement ? ux : x + off[0];
    v[3 * q + 1] = displacement ? uy : y + off[1];
  };
  for (size_t k = 0; k < S.n; ++k) {
    const double ux = S.r.u[3 * k], uy = S.r.u[3 * k + 1], th = S.r.u[3 * k + 2];
    put(k, p.x[k], p.y[k], ux, uy);
    for (int c = 0; c < S.sides; ++c) {
      const double a = 2.0 * M_PI * c / S.sides;
      const double dx = p.r[k] * std::cos(a), dy = p.r[k] * std::sin(a);
      put(S.n + k * S.sides + c, p.x[k] + dx, p.y[k] + dy, ux - th * dy, uy + th * dx);
    }
  }
  return v;
}

double von_mises(double a, double b, double t) {  // plane stress
  return std::sqrt(a * a - a * b + b * b + 3.0 * t * t);
}

// One component (0 xx, 1 yy, 2 tau, 3 von Mises) of one of the particles' three stresses:
// 0 the window stress the report compares, 1 the particle's own consistent stress, 2 eq. (10).
std::vector<double> stress_values(const Source& S, int which, int component) {
  std::vector<double> v = S.cells();
  const ParticleStress& c = S.r.consistent;
  for (size_t k = 0; k < S.n; ++k) {
    std::array<double, 3> t{NAN, NAN, NAN};
    if (which == 0 && S.of[k] >= 0 && static_cast<size_t>(S.of[k]) < S.ws.size())
      t = S.ws[S.of[k]];
    else if (which == 1 && c.xx.size() == S.n)
      t = {c.xx[k], c.yy[k], c.txy(k)};
    else if (which == 2)
      t = {S.r.stress.xx[k], S.r.stress.yy[k], S.r.stress.txy(k)};
    v[S.at(k)] = component < 3 ? t[component] : von_mises(t[0], t[1], t[2]);
  }
  return v;
}

// The three stresses of each particle as cell arrays: the window stress the report compares
// (sigma_*_Pa), the particle's own consistent stress (sigma_*_particle_Pa) and eq. (10)
// (sigma_*_eq10_Pa), each with its von Mises value; and window_centre. The default names carry
// the window stress, not the per-particle consistent stress the windows sum: that one reads
// about 2 lambda times the continuum's stress on the surface rows (their half cells carry
// full-depth bonds; dem/README.md, "Windows"), so its extremes are not the report's, while a
// window's are (the same windows: dem/windows.h).
void stress_arrays(const Source& S, Appended& a, std::ostringstream& x, const char* in) {
  const size_t nc = S.n + S.nb;
  const char* suffix[3] = {"", "_particle", "_eq10"};
  const char* name[4] = {"sigma_xx", "sigma_yy", "tau_xy", "von_mises"};
  for (int w = 0; w < 3; ++w)
    for (int c = 0; c < 4; ++c)
      a.array<double>(x, "Float64", std::string(name[c]) + suffix[w] + "_Pa", 1, nc,
                      [&S, w, c] { return stress_values(S, w, c); }, in);
  a.array<double>(x, "Float64", "window_centre", 1, nc, [&S] {
    std::vector<double> v = S.cells();
    for (size_t k = 0; k < S.n; ++k)
      v[S.at(k)] = S.of[k] >= 0 ? S.windows[S.of[k]].centre : -1;
    return v;
  }, in);
}

// The particles' other cell arrays: radius, rotation, velocity, and the caller's.
void particle_arrays(const Source& S, Appended& a, std::ostringstream& x, const char* in) {
  const size_t nc = S.n + S.nb;
  auto per_particle = [&S](auto value) {
    std::vector<double> v = S.cells();
    for (size_t k = 0; k < S.n; ++k) v[S.at(k)] = value(k);
    return v;
  };
  a.array<double>(x, "Float64", "radius_m", 1, nc, [&S, per_particle] {
    return per_particle([&S](size_t k) { return S.m.particles.r[k]; });
  }, in);
  a.array<double>(x, "Float64", "rotation_rad", 1, nc, [&S, per_particle] {
    return per_particle([&S](size_t k) { return S.r.u[3 * k + 2]; });
  }, in);
  a.array<double>(x, "Float64", "velocity_m_s", 3, 3 * nc, [&S] {
    std::vector<double> v = S.cells(3);
    for (size_t k = 0; k < S.n; ++k)
      for (int c = 0; c < 3; ++c)
        v[3 * S.at(k) + c] = S.velocity.size() && c < 2 ? S.velocity[3 * k + c] : 0.0;
    return v;
  }, in);
  for (const VtpArray& e : S.e.particle) {
    if (e.values.size() != S.n * e.components)
      throw SolverError("VTK: array " + e.name + " has " + std::to_string(e.values.size()) +
                        " values, not " + std::to_string(e.components) + " per particle");
    a.array<double>(x, "Float64", e.name, e.components, nc * e.components, [&S, &e] {
      std::vector<double> v = S.cells(e.components);
      std::copy(e.values.begin(), e.values.end(), v.begin() + S.nb * e.components);
      return v;
    }, in);
  }
}

// The bonds' cell arrays (0 on the particles' cells) and cell_kind (1 a bond, 0 a particle).
void bond_arrays(const Source& S, Appended& a, std::ostringstream& x, const char* in) {
  const size_t nc = S.n + S.nb;
  const BondState& B = S.r.bonds;
  a.array<int32_t>(x, "Int32", "cell_kind", 1, nc, [&S, nc] {
    std::vector<int32_t> v(nc, 0);
    std::fill(v.begin(), v.begin() + S.nb, 1);
    return v;
  }, in);
  auto bond = [&S, nc](const std::vector<double>& b) {
    std::vector<double> v(nc, 0.0);
    std::copy(b.begin(), b.begin() + S.nb, v.begin());
    return v;
  };
  a.array<double>(x, "Float64", "normal_force_N", 1, nc, [&B, bond] { return bond(B.N); }, in);
  a.array<double>(x, "Float64", "shear_force_N", 1, nc, [&B, bond] { return bond(B.V); }, in);
  a.array<double>(x, "Float64", "moment_Nm", 1, nc, [&S, &B, nc] {
    std::vector<double> v(nc, 0.0);  // the end moment of larger magnitude
    for (size_t b = 0; b < S.nb; ++b)
      v[b] = std::abs(B.Mi[b]) >= std::abs(B.Mj[b]) ? B.Mi[b] : B.Mj[b];
    return v;
  }, in);
  a.array<double>(x, "Float64", "bond_sigma_max_Pa", 1, nc,
                  [&B, bond] { return bond(B.sigma_max); }, in);
  a.array<double>(x, "Float64", "bond_sigma_min_Pa", 1, nc,
                  [&B, bond] { return bond(B.sigma_min); }, in);
  a.array<double>(x, "Float64", "bond_tau_Pa", 1, nc, [&B, bond] { return bond(B.tau); }, in);
  a.array<int32_t>(x, "Int32", "broken", 1, nc, [&S, &B, nc] {
    std::vector<int32_t> v(nc, 0);
    for (size_t b = 0; b < S.nb; ++b) v[b] = B.broken[b];
    return v;
  }, in);
}

// The bonds' lines between the centres, then the particles' polygons through their corners.
void topology(const Source& S, Appended& a, std::ostringstream& x, const char* in) {
  x << "      <Lines>\n";
  a.array<int64_t>(x, "Int64", "connectivity", 1, 2 * S.nb, [&S] {
    std::vector<int64_t> v(2 * S.nb);
    for (size_t b = 0; b < S.nb; ++b) {
      v[2 * b] = S.m.bonds.i[b];
      v[2 * b + 1] = S.m.bonds.j[b];
    }
    return v;
  }, in);
  a.array<int64_t>(x, "Int64", "offsets", 1, S.nb, [&S] {
    std::vector<int64_t> v(S.nb);
    for (size_t b = 0; b < S.nb; ++b) v[b] = static_cast<int64_t>(2 * b + 2);
    return v;
  }, in);
  x << "      </Lines>\n      <Polys>\n";
  a.array<int64_t>(x, "Int64", "connectivity", 1, S.n * S.sides, [&S] {
    std::vector<int64_t> v(S.n * S.sides);
    for (size_t q = 0; q < v.size(); ++q) v[q] = static_cast<int64_t>(S.n + q);
    return v;
  }, in);
  a.array<int64_t>(x, "Int64", "offsets", 1, S.n, [&S] {
    std::vector<int64_t> v(S.n);
    for (size_t k = 0; k < S.n; ++k) v[k] = static_cast<int64_t>((k + 1) * S.sides);
    return v;
  }, in);
  x << "      </Polys>\n";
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
  Source S{m, r, velocity, extras, disc_sides(static_cast<long>(n)), n, nb, {}, {}, {}};
  S.windows = comparison_windows(m);
  S.ws = extras.window_stress;
  if (S.ws.empty() && r.consistent.xx.size() == n && !S.windows.empty())
    S.ws = window_stress(m, r.consistent, S.windows);
  S.of = particle_windows(m, S.windows);

  std::ostringstream x;
  x.precision(17);
  Appended a;
  const char* in = "        ";
  vtk::head(x);
  field_data(extras, a, x);
  x << "    <Piece NumberOfPoints=\"" << S.points() << "\" NumberOfVerts=\"0\" "
    << "NumberOfLines=\"" << nb << "\" NumberOfStrips=\"0\" NumberOfPolys=\"" << n << "\">\n"
    << "      <PointData Vectors=\"displacement_m\">\n";
  a.array<double>(x, "Float64", "displacement_m", 3, 3 * S.points(),
                  [&S] { return point_values(S, true); }, in);
  x << "      </PointData>\n      <CellData Scalars=\"sigma_xx_Pa\">\n";
  stress_arrays(S, a, x, in);
  particle_arrays(S, a, x, in);
  bond_arrays(S, a, x, in);
  x << "      </CellData>\n      <Points>\n";
  a.array<double>(x, "Float64", "Points", 3, 3 * S.points(),
                  [&S] { return point_values(S, false); }, in);
  x << "      </Points>\n";
  topology(S, a, x, in);
  x << "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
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

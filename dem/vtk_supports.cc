// The supports, loads and reactions of a DEM state as a .vtp of their own (dem/vtk_output.h):
// what the DEM's .vtp cannot show on its particles, glyph-ready (vectors at points).
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "dem/vtk_output.h"
#include "dem/vtk_xml.h"

namespace bbm::dem {

namespace {

enum Marker : int32_t { kSupport = 0, kLoad = 1, kPlate = 2, kAnchor = 3 };
enum Kind : int32_t { kNone = 0, kFixed = 1, kPinned = 2, kRoller = 3, kPlateTied = 4,
                      kWallAnchor = 5 };

struct Markers {
  std::vector<double> pts, reaction, load;
  std::vector<int32_t> particle, hx, hy, hr, kind;    // per point
  std::vector<int32_t> vconn, lconn;                  // point indices
  std::vector<int32_t> vmarker, vkind, lmarker, lkind;  // per cell
  std::array<double, 2> off{0.0, 0.0};

  int32_t point(double x, double y, int32_t k, std::array<int32_t, 3> holds, int32_t what) {
    pts.insert(pts.end(), {x + off[0], y + off[1], 0.0});
    reaction.insert(reaction.end(), {0.0, 0.0, 0.0});
    load.insert(load.end(), {0.0, 0.0, 0.0});
    particle.push_back(k);
    hx.push_back(holds[0]);
    hy.push_back(holds[1]);
    hr.push_back(holds[2]);
    kind.push_back(what);
    return static_cast<int32_t>(particle.size() - 1);
  }
  void vertex(int32_t q, int32_t marker) {
    vconn.push_back(q);
    vmarker.push_back(marker);
    vkind.push_back(kind[q]);
  }
};

// What a particle's support holds, from its DOFs: held outright, or tied to a bearing plate.
Kind kind_of(const std::array<int32_t, 3>& h) {
  if (h[0] == 2 || h[1] == 2 || h[2] == 2) return kPlateTied;
  if (h[0] && h[1] && h[2]) return kFixed;
  if (h[0] && h[1]) return kPinned;
  return kRoller;
}

// A vertex per held or tied particle at its support point, with its reaction K u - f_ext on
// the constrained translations (as the consistent stress counts it, dem/stress.cc).
void support_markers(const Model& m, const Result& r, Markers& mk) {
  const int n = m.particles.size();
  std::vector<int32_t> state(m.held.begin(), m.held.end());  // 1 held
  for (const Tie& t : m.ties) state[t.slave] = state[t.master] = 2;
  Eigen::VectorXd ku;
  internal_forces(m, r.u, ku);
  for (int k = 0; k < n; ++k) {
    const std::array<int32_t, 3> h{state[3 * k], state[3 * k + 1], state[3 * k + 2]};
    if (!h[0] && !h[1] && !h[2]) continue;
    const auto at = support_point(m, k);
    const int32_t q = mk.point(at[0], at[1], k, h, kind_of(h));
    for (int d = 0; d < 2; ++d)
      if (h[d]) mk.reaction[3 * q + d] = ku[3 * k + d] - m.f_ext[3 * k + d];
    mk.vertex(q, kSupport);
  }
  // A wall anchor's reaction: the anchor's force on its particle is -K_a u_p, so the wall
  // pushes the body with that force at the wall point (the anchor is part of K u above, so a
  // free anchored particle has K u - f_ext = 0 and its support force is this one).
  for (const Anchor& a : m.anchors) {
    const Eigen::Vector3d F = -(a.K * r.u.segment<3>(3 * a.particle));
    const std::array<int32_t, 3> h{a.held[0], a.held[1], a.held[2]};
    const int32_t q = mk.point(a.x, a.y, a.particle, h, kWallAnchor);
    mk.reaction[3 * q] = F[0];
    mk.reaction[3 * q + 1] = F[1];
    mk.vertex(q, kAnchor);
  }
  for (const PointLoad& l : m.loads) {
    const int32_t q = mk.point(l.x, l.y, l.particle, {0, 0, 0}, kNone);
    mk.load[3 * q] = l.fx;
    mk.load[3 * q + 1] = l.fy;
    mk.vertex(q, kLoad);
  }
}

Kind bearing_kind(SupportKind k) {
  switch (k) {
    case SupportKind::fixed: return kFixed;
    case SupportKind::pinned: return kPinned;
    default: return kRoller;
  }
}

// A line per bearing plate along its edge (a point bearing: a vertex), support_kind its holds.
void plate_markers(const Scene& s, Markers& mk) {
  const double W = s.geometry.width, H = s.geometry.height;
  for (const Bearing& b : s.bearings) {
    auto at = [&](double t) -> std::array<double, 2> {
      switch (b.edge) {
        case Edge::bottom: return {t, 0.0};
        case Edge::top: return {t, H};
        case Edge::left: return {0.0, t};
        case Edge::right: return {W, t};
      }
      return {t, 0.0};
    };
    const Kind k = bearing_kind(b.holds);
    const auto p0 = at(b.point() ? b.at : b.lo()), p1 = at(b.hi());
    const int32_t q0 = mk.point(p0[0], p0[1], -1, {0, 0, 0}, k);
    if (b.point()) {
      mk.vertex(q0, kPlate);
      continue;
    }
    const int32_t q1 = mk.point(p1[0], p1[1], -1, {0, 0, 0}, k);
    mk.lconn.insert(mk.lconn.end(), {q0, q1});
    mk.lmarker.push_back(kPlate);
    mk.lkind.push_back(k);
  }
}

template <class T>
std::vector<T> joined(const std::vector<T>& a, const std::vector<T>& b) {
  std::vector<T> c = a;
  c.insert(c.end(), b.begin(), b.end());
  return c;
}

}  // namespace

void write_supports_vtp(const std::string& path, const Scene& s, const Model& m,
                        const Result& r, std::array<double, 2> offset) {
  vtk::check_finite(r.u.data(), r.u.size(), "displacement", path);
  Markers mk;
  mk.off = offset;
  support_markers(m, r, mk);
  plate_markers(s, mk);
  const size_t nv = mk.vconn.size(), nl = mk.lmarker.size();
  std::vector<int64_t> vconn(mk.vconn.begin(), mk.vconn.end()), voff(nv),
      lconn(mk.lconn.begin(), mk.lconn.end()), loff(nl);
  for (size_t k = 0; k < nv; ++k) voff[k] = static_cast<int64_t>(k + 1);
  for (size_t k = 0; k < nl; ++k) loff[k] = static_cast<int64_t>(2 * k + 2);

  std::ostringstream x;
  x.precision(17);
  vtk::Appended a;
  const char* in = "        ";
  vtk::head(x);
  x << "    <FieldData>\n";
  vtk::Appended::text(x, "legend",
                      "marker: 0 a support, 1 a load, 2 a bearing plate, 3 a wall anchor; "
                      "support_kind: 1 fixed, 2 pinned, 3 roller, 4 a particle tied to a bearing "
                      "plate, 5 a wall anchor's point, 0 a load; holds_*: 0 free, 1 held, 2 tied; "
                      "reaction_N: the support's force on the body, load_N: the load's",
                      "      ");
  a.array(x, "Float64", "offset_m", 3, std::vector<double>{offset[0], offset[1], 0.0}, "      ",
          true);
  x << "    </FieldData>\n";
  x << "    <Piece NumberOfPoints=\"" << mk.particle.size() << "\" NumberOfVerts=\"" << nv
    << "\" NumberOfLines=\"" << nl << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    << "      <PointData Vectors=\"reaction_N\">\n";
  a.array(x, "Float64", "reaction_N", 3, mk.reaction, in);
  a.array(x, "Float64", "load_N", 3, mk.load, in);
  a.array(x, "Int32", "particle", 1, mk.particle, in);
  a.array(x, "Int32", "holds_u_x", 1, mk.hx, in);
  a.array(x, "Int32", "holds_u_y", 1, mk.hy, in);
  a.array(x, "Int32", "holds_rotation", 1, mk.hr, in);
  a.array(x, "Int32", "support_kind", 1, mk.kind, in);
  x << "      </PointData>\n      <CellData Scalars=\"marker\">\n";
  a.array(x, "Int32", "marker", 1, joined(mk.vmarker, mk.lmarker), in);
  a.array(x, "Int32", "support_kind", 1, joined(mk.vkind, mk.lkind), in);
  x << "      </CellData>\n      <Points>\n";
  a.array(x, "Float64", "Points", 3, mk.pts, in);
  x << "      </Points>\n      <Verts>\n";
  a.array(x, "Int64", "connectivity", 1, vconn, in);
  a.array(x, "Int64", "offsets", 1, voff, in);
  x << "      </Verts>\n      <Lines>\n";
  a.array(x, "Int64", "connectivity", 1, lconn, in);
  a.array(x, "Int64", "offsets", 1, loff, in);
  x << "      </Lines>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
  vtk::write(path, x, a);
}

}  // namespace bbm::dem

#include "dem/stress.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "dem/model.h"

namespace bbm::dem {

double polygon_area(const Polygon& poly) {
  double a = 0;
  for (size_t k = 0; k < poly.size(); ++k) {
    const auto& p = poly[k];
    const auto& q = poly[(k + 1) % poly.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

namespace {

// Sutherland-Hodgman: the part of `poly` where n . x <= c, written into `out` (cleared first;
// its capacity is kept, so a loop that clips many cells allocates nothing after the first).
void clip_into(const Polygon& poly, double nx, double ny, double c, Polygon& out) {
  out.clear();
  const size_t n = poly.size();
  for (size_t k = 0; k < n; ++k) {
    const auto& a = poly[k];
    const auto& b = poly[(k + 1) % n];
    const double da = nx * a[0] + ny * a[1] - c, db = nx * b[0] + ny * b[1] - c;
    if (da <= 0) out.push_back(a);
    if ((da < 0) != (db < 0) && da != db) {
      const double t = da / (da - db);
      out.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
    }
  }
}

// Whether every vertex lies strictly inside n . x < c: then clip_into would copy `poly` as it is
// (no vertex dropped, no edge crossing), so the clip can be skipped with the same bits.
bool strictly_inside(const Polygon& poly, double nx, double ny, double c) {
  for (const auto& a : poly)
    if (!(nx * a[0] + ny * a[1] - c < 0)) return false;
  return true;
}

}  // namespace

double area_in_box(const Polygon& poly, double x0, double x1, double y0, double y1) {
  // Clipped through two buffers kept by the thread: no allocation after the first call.
  thread_local Polygon a, b;
  clip_into(poly, -1, 0, -x0, a);
  clip_into(a, 1, 0, x1, b);
  clip_into(b, 0, -1, -y0, a);
  clip_into(a, 0, 1, y1, b);
  return b.size() < 3 ? 0.0 : polygon_area(b);
}

Tiles power_tiles(const Particles& p, const Geometry& body) {
  const int n = p.size();
  Tiles t;
  const double W = body.width, H = body.height;
  // A hand-made model without a body rectangle around its particles (a chain in a test) has
  // no tiles and no consistent stress.
  bool inside = W > 0 && H > 0 && n > 0;
  const double eps = 1e-9 * std::max(W, H);  // centres on the outline, up to round-off
  for (int k = 0; inside && k < n; ++k)
    inside = p.x[k] >= -eps && p.x[k] <= W + eps && p.y[k] >= -eps && p.y[k] <= H + eps;
  if (!inside) return t;
  t.cell.resize(n);
  t.area.resize(n);
  t.box.resize(n);
  // Neighbours within 5 r_max (two and a half centre spacings of the largest discs) through a
  // bucket grid of that size; the tiling check below catches a packing this misses.
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  const double reach = 5.0 * rmax;
  const int gx = std::max(1, static_cast<int>(std::ceil(W / reach)));
  const int gy = std::max(1, static_cast<int>(std::ceil(H / reach)));
  std::vector<std::vector<int>> bucket(static_cast<size_t>(gx) * gy);
  auto bx = [&](double x) { return std::clamp(static_cast<int>(x / reach), 0, gx - 1); };
  auto by = [&](double y) { return std::clamp(static_cast<int>(y / reach), 0, gy - 1); };
  for (int k = 0; k < n; ++k) bucket[by(p.y[k]) * gx + bx(p.x[k])].push_back(k);
  double total = 0;
  Polygon cell, next;  // reused: the clips of 300k cells would otherwise allocate ~50 each
  for (int k = 0; k < n; ++k) {
    cell.assign({{0, 0}, {W, 0}, {W, H}, {0, H}});  // the body, in its capacity
    const int cx = bx(p.x[k]), cy = by(p.y[k]);
    for (int j = std::max(0, cy - 1); j <= std::min(gy - 1, cy + 1); ++j)
      for (int i = std::max(0, cx - 1); i <= std::min(gx - 1, cx + 1); ++i)
        for (int q : bucket[j * gx + i]) {
          if (q == k) continue;
          // Power bisector: |x - x_k|^2 - r_k^2 <= |x - x_q|^2 - r_q^2, i.e.
          // 2 (x_q - x_k) . x <= |x_q|^2 - |x_k|^2 - r_q^2 + r_k^2.
          const double ax = 2 * (p.x[q] - p.x[k]), ay = 2 * (p.y[q] - p.y[k]);
          if (ax == 0 && ay == 0) throw SolverError("tiles: two particles at one point");
          const double c = p.x[q] * p.x[q] + p.y[q] * p.y[q] - p.x[k] * p.x[k] -
                           p.y[k] * p.y[k] - p.r[q] * p.r[q] + p.r[k] * p.r[k];
          // Once the near neighbours have cut the cell, most bisectors miss it: skipping those
          // halves the time (BM_PowerTiles) and changes no bit (the clip would copy the cell).
          if (strictly_inside(cell, ax, ay, c)) continue;
          clip_into(cell, ax, ay, c, next);
          cell.swap(next);
          if (cell.size() < 3) break;
        }
    t.area[k] = cell.size() < 3 ? 0.0 : polygon_area(cell);
    t.cell[k] = cell;  // a copy of its own size; `cell` keeps its capacity for the next one
    std::array<double, 4> bb{INFINITY, -INFINITY, INFINITY, -INFINITY};
    for (const auto& v : cell) {
      bb[0] = std::min(bb[0], v[0]);
      bb[1] = std::max(bb[1], v[0]);
      bb[2] = std::min(bb[2], v[1]);
      bb[3] = std::max(bb[3], v[1]);
    }
    t.box[k] = bb;
    total += t.area[k];
  }
  if (!(std::abs(total - W * H) <= 1e-9 * W * H)) {
    std::ostringstream s;
    s << "tiles: the particles' power cells add up to " << total << " m^2, not the body's "
      << W * H << " m^2 (a packing sparser than the tile search)";
    throw SolverError(s.str());
  }
  return t;
}

std::array<double, 2> support_point(const Model& m, int k) {
  const Particles& p = m.particles;
  // The edge the particle is held on: an edge support first, else any edge it is on (a
  // bearing's particles lie on its edge).
  int edge = -1;
  for (const bool supported_only : {true, false})
    for (Edge e : kAllEdges) {
      if (edge >= 0) break;
      if (supported_only && m.supports[static_cast<int>(e)] == SupportKind::none) continue;
      const auto& on = p.on(e);
      if (std::find(on.begin(), on.end(), k) != on.end()) edge = static_cast<int>(e);
    }
  switch (edge) {
    case static_cast<int>(Edge::left): return {0.0, p.y[k]};
    case static_cast<int>(Edge::right): return {m.body.width, p.y[k]};
    case static_cast<int>(Edge::bottom): return {p.x[k], 0.0};
    case static_cast<int>(Edge::top): return {p.x[k], m.body.height};
  }
  return {p.x[k], p.y[k]};
}

ParticleStress consistent_stress(const Model& m, const Eigen::VectorXd& u,
                                 const ParticleStress& bond_part) {
  const Particles& p = m.particles;
  const int n = p.size();
  if (static_cast<int>(m.tiles.area.size()) != n) return {};  // no tiles (see power_tiles)
  ParticleStress s = bond_part;
  auto add = [&](int k, double ax, double ay, double fx, double fy) {
    s.xx[k] += ax * fx;
    s.xy[k] += ax * fy;
    s.yx[k] += ay * fx;
    s.yy[k] += ay * fy;
  };
  for (const PointLoad& l : m.loads) add(l.particle, l.x - p.x[l.particle], l.y - p.y[l.particle],
                                         l.fx, l.fy);
  // Reactions: what the supports add to the particle, K u - f_ext on its held or tied
  // translations (a bearing plate's ties carry constraint forces too).
  Eigen::VectorXd ku;
  internal_forces(m, u, ku);
  std::vector<uint8_t> constrained(m.held.begin(), m.held.end());
  for (const Tie& t : m.ties) constrained[t.slave] = constrained[t.master] = 1;
  for (int k = 0; k < n; ++k) {
    const bool hx = constrained[3 * k], hy = constrained[3 * k + 1];
    if (!hx && !hy) continue;
    const double rx = hx ? ku[3 * k] - m.f_ext[3 * k] : 0.0;
    const double ry = hy ? ku[3 * k + 1] - m.f_ext[3 * k + 1] : 0.0;
    const auto at = support_point(m, k);
    add(k, at[0] - p.x[k], at[1] - p.y[k], rx, ry);
  }
  for (int k = 0; k < n; ++k) {
    const double V = m.tiles.area[k] * m.thickness;
    if (!(V > 0)) throw SolverError("consistent stress: a particle whose tile is empty");
    s.xx[k] /= V;
    s.xy[k] /= V;
    s.yx[k] /= V;
    s.yy[k] /= V;
  }
  return s;
}

std::array<double, 2> primitive_cell(const Model& m) {
  const Particles& p = m.particles;
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  std::vector<double> ys;
  for (int k = 0; k < p.size(); ++k)
    if (p.r[k] >= 0.999 * rmax) ys.push_back(p.y[k]);
  std::sort(ys.begin(), ys.end());
  double pitch = INFINITY;
  for (size_t k = 1; k < ys.size(); ++k)
    if (ys[k] - ys[k - 1] > 1e-3 * rmax) pitch = std::min(pitch, ys[k] - ys[k - 1]);
  // Square packings: rows 2 r apart; hexagonal: the fitted row pitch. A single row: 2 r.
  return {2.0 * rmax, std::isfinite(pitch) ? pitch : 2.0 * rmax};
}

std::vector<Window> coarse_windows(const Model& m, double a, double c) {
  const Particles& p = m.particles;
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  std::vector<Window> out;
  for (int k = 0; k < p.size(); ++k) {
    if (p.r[k] < 0.999 * rmax) continue;
    Window w;
    w.centre = k;
    w.x0 = std::max(0.0, p.x[k] - 0.5 * a);
    w.x1 = std::min(m.body.width, p.x[k] + 0.5 * a);
    w.y0 = std::max(0.0, p.y[k] - 0.5 * c);
    w.y1 = std::min(m.body.height, p.y[k] + 0.5 * c);
    if (w.area() > 0) out.push_back(w);
  }
  return out;
}

std::vector<std::array<double, 3>> window_stress(const Model& m, const ParticleStress& s,
                                                 const std::vector<Window>& w) {
  const Particles& p = m.particles;
  std::vector<std::array<double, 3>> out(w.size(), {0.0, 0.0, 0.0});
  if (s.xx.empty() || w.empty()) return out;
  // A tile lies within 2.5 r_max of its centre in these packings (power_tiles searches 5 r_max
  // for its faces); candidates come from a bucket grid of the windows' size.
  const double rmax = *std::max_element(p.r.begin(), p.r.end());
  const double cell = std::max(w.front().x1 - w.front().x0, 2.0 * rmax) + 5.0 * rmax;
  const int gx = std::max(1, static_cast<int>(std::ceil(m.body.width / cell)));
  const int gy = std::max(1, static_cast<int>(std::ceil(m.body.height / cell)));
  std::vector<std::vector<int>> bucket(static_cast<size_t>(gx) * gy);
  auto bx = [&](double x) { return std::clamp(static_cast<int>(x / cell), 0, gx - 1); };
  auto by = [&](double y) { return std::clamp(static_cast<int>(y / cell), 0, gy - 1); };
  for (int k = 0; k < p.size(); ++k) bucket[by(p.y[k]) * gx + bx(p.x[k])].push_back(k);
  // Most candidates lie strictly outside a window or strictly inside it: then the four clips of
  // area_in_box would drop every vertex or copy the tile unchanged, so the area is 0 or the
  // tile's own, with the same bits, and the tiles' boxes tell which without clipping (at 10^6
  // particles the clips took a third of a run).
  const std::vector<std::array<double, 4>>& box = m.tiles.box;
  for (size_t q = 0; q < w.size(); ++q) {
    const Window& win = w[q];
    const double cx = 0.5 * (win.x0 + win.x1), cy = 0.5 * (win.y0 + win.y1);
    double sum[3] = {0, 0, 0};
    for (int j = std::max(0, by(cy) - 1); j <= std::min(gy - 1, by(cy) + 1); ++j)
      for (int i = std::max(0, bx(cx) - 1); i <= std::min(gx - 1, bx(cx) + 1); ++i)
        for (int k : bucket[j * gx + i]) {
          const auto& bb = box[k];
          if (bb[1] < win.x0 || bb[0] > win.x1 || bb[3] < win.y0 || bb[2] > win.y1) continue;
          const bool inside = bb[0] > win.x0 && bb[1] < win.x1 && bb[2] > win.y0 && bb[3] < win.y1;
          const double a = inside ? m.tiles.area[k]
                                  : area_in_box(m.tiles.cell[k], win.x0, win.x1, win.y0, win.y1);
          if (a <= 0) continue;
          sum[0] += a * s.xx[k];
          sum[1] += a * s.yy[k];
          sum[2] += a * s.txy(k);
        }
    for (int d = 0; d < 3; ++d) out[q][d] = sum[d] / win.area();
  }
  return out;
}

}  // namespace bbm::dem

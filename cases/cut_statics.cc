// Statics of a section cut (cases/cut_statics.h).
#include "cases/cut_statics.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "cases/beam_statics.h"

namespace bbm {

namespace {

// A load spread uniformly over [a, b] at height y (a = b: a point force) [N/m, or N].
struct Piece {
  double a = 0, b = 0, y = 0, qx = 0, qy = 0;
  bool point() const { return a == b; }
};

std::vector<Piece> pieces(const Scene& s) {
  const double W = s.geometry.width, H = s.geometry.height;
  std::vector<Piece> out;
  // A load on a vertical edge acts at x = 0 or W: for N, V and M about any point only its
  // resultant matters, q H at mid-height.
  auto vertical = [&](Edge e, double lo, double hi, const Vec2& q) {
    const double x = e == Edge::left ? 0.0 : W, len = hi - lo;
    out.push_back({x, x, 0.5 * (lo + hi), q.x * len, q.y * len});
  };
  for (Edge e : kAllEdges) {
    const EdgeLoad& l = s.load(e);
    if (!l.present) continue;
    if (e == Edge::left || e == Edge::right)
      vertical(e, 0.0, H, l.line_load);
    else
      out.push_back({0.0, W, e == Edge::top ? H : 0.0, l.line_load.x, l.line_load.y});
  }
  for (const PatchLoad& p : s.patches) {
    if (p.edge == Edge::left || p.edge == Edge::right)
      vertical(p.edge, p.lo(), p.hi(), p.line_load);
    else
      out.push_back({p.lo(), p.hi(), p.edge == Edge::top ? H : 0.0, p.line_load.x,
                     p.line_load.y});
  }
  return out;
}

// The resultant of the pieces right of `split`, about (x, yc).
CutStatics right_of(const std::vector<Piece>& ps, double split, double x, double yc) {
  CutStatics c;
  for (const Piece& p : ps) {
    double fx, fy, at;
    if (p.point()) {
      if (p.a < split) continue;
      fx = p.qx;
      fy = p.qy;
      at = p.a;
    } else {
      const double lo = std::max(p.a, split);
      if (p.b <= lo) continue;
      fx = p.qx * (p.b - lo);
      fy = p.qy * (p.b - lo);
      at = 0.5 * (lo + p.b);
    }
    c.N += fx;
    c.V += fy;
    c.M += (at - x) * fy - (p.y - yc) * fx;
  }
  return c;
}

// Every support's extent along x: [lo, hi].
std::vector<std::pair<double, double>> support_extents(const Scene& s) {
  const double W = s.geometry.width;
  std::vector<std::pair<double, double>> out;
  for (Edge e : kAllEdges) {
    if (s.support(e) == SupportKind::none) continue;
    if (e == Edge::left) out.push_back({0.0, 0.0});
    if (e == Edge::right) out.push_back({W, W});
    if (e == Edge::bottom || e == Edge::top) out.push_back({0.0, W});
  }
  for (const Bearing& b : s.bearings) {
    if (b.edge == Edge::left) out.push_back({0.0, 0.0});
    if (b.edge == Edge::right) out.push_back({W, W});
    if (b.edge == Edge::bottom || b.edge == Edge::top) out.push_back({b.lo(), b.hi()});
  }
  return out;
}

}  // namespace

std::optional<CutStatics> cut_statics(const Scene& s, double x, double yc) {
  std::vector<Piece> ps = pieces(s);
  bool left = false, right = false;
  for (const auto& [lo, hi] : support_extents(s)) {
    left = left || lo < x;
    right = right || hi > x;
  }
  if (!right) {  // the right part is a free body: its loads
    CutStatics c = right_of(ps, x, x, yc);
    c.why = "every support lies left of the cut: the right part carries the loads alone";
    return c;
  }
  if (!left) {  // the left part is: minus its loads, all loads minus the right part's
    const CutStatics all = right_of(ps, -INFINITY, x, yc), r = right_of(ps, x, x, yc);
    CutStatics c;
    c.N = -(all.N - r.N);
    c.V = -(all.V - r.V);
    c.M = -(all.M - r.M);
    c.why = "every support lies right of the cut: the left part carries the loads alone";
    return c;
  }
  if (simple_beam_unsupported(s).empty()) {
    // A cut through a plate has the plate's unknown distribution of its reaction on either side.
    for (const Bearing& b : s.bearings)
      if (b.lo() < x && x < b.hi()) return std::nullopt;
    // The reactions as point loads at the bearings' centres (beam_statics.h): then the body is
    // free and the right part's forces are its resultant.
    double xa = std::min(s.bearings[0].at, s.bearings[1].at);
    double xb = std::max(s.bearings[0].at, s.bearings[1].at);
    double F = 0, Ma = 0;
    for (const Piece& p : ps) {
      const double f = p.point() ? p.qy : p.qy * (p.b - p.a);
      F += f;
      Ma += f * (0.5 * (p.a + p.b) - xa);
    }
    const double rb = -Ma / (xb - xa), ra = -F - rb;  // upward: they balance the loads
    ps.push_back({xa, xa, 0.0, 0.0, ra});
    ps.push_back({xb, xb, 0.0, 0.0, rb});
    CutStatics c = right_of(ps, x, x, yc);
    c.why = "a beam on two bearings: the reactions by statics, at the bearings' centres";
    return c;
  }
  return std::nullopt;
}

double load_scale(const Scene& s) {
  double f = 0;
  for (const Piece& p : pieces(s))
    f += std::hypot(p.qx, p.qy) * (p.point() ? 1.0 : p.b - p.a);
  return f;
}

}  // namespace bbm

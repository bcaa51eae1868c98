#include "dem/supports.h"

#include <algorithm>
#include <cmath>

#include "cases/supports.h"
#include "dem/model.h"

namespace bbm::dem {

namespace {

double coord(const Particles& p, Edge e, int k) { return along(e, p.x[k], p.y[k]); }

}  // namespace

std::vector<std::pair<double, double>> tributary_stretches(const std::vector<double>& t,
                                                           double L) {
  const size_t n = t.size();
  std::vector<std::pair<double, double>> w(n);
  for (size_t k = 0; k < n; ++k)
    w[k] = {k == 0 ? 0.0 : 0.5 * (t[k - 1] + t[k]), k + 1 == n ? L : 0.5 * (t[k] + t[k + 1])};
  return w;
}

std::vector<int> bearing_particles(const Particles& p, const Scene& s, const Bearing& b) {
  const auto& on = p.on(b.edge);
  std::vector<int> out;
  if (on.empty()) return out;
  const double tol = 1e-9 * s.geometry.edge_length(b.edge);
  if (!b.point())
    for (int k : on) {
      const double t = coord(p, b.edge, k);
      if (t >= b.lo() - tol && t <= b.hi() + tol) out.push_back(k);
    }
  if (out.empty()) {
    int best = on.front();
    for (int k : on)
      if (std::abs(coord(p, b.edge, k) - b.at) < std::abs(coord(p, b.edge, best) - b.at) - tol)
        best = k;
    out.push_back(best);
  }
  return out;
}

void apply_bearings(Model& m, const Scene& s) {
  const Particles& p = m.particles;
  std::vector<uint8_t> slave(m.held.size(), 0);
  auto hold = [&](int k, int d) { m.held[3 * k + d] = 1; };
  for (const Bearing& b : s.bearings) {
    const std::vector<int> ks = bearing_particles(p, s, b);
    const int normal = horizontal(b.edge) ? 1 : 0, tangent = 1 - normal;
    const bool hx = b.holds != SupportKind::roller_x, hy = b.holds != SupportKind::roller_y;
    if (ks.size() == 1 || b.holds == SupportKind::fixed) {
      for (int k : ks) {
        if (hx) hold(k, 0);
        if (hy) hold(k, 1);
        if (b.holds == SupportKind::fixed) hold(k, 2);
      }
      continue;
    }
    // A rigid plate hinged at its centre: u_normal(k) = theta (t_k - t_c).
    const auto free_dof = [&](int k, int d) { return !m.held[3 * k + d] && !slave[3 * k + d]; };
    int master = -1;
    for (int k : ks)
      if (free_dof(k, normal) &&
          (master < 0 || std::abs(coord(p, b.edge, k) - b.at) >
                             std::abs(coord(p, b.edge, master) - b.at) + 1e-12))
        master = k;
    const double arm = master < 0 ? 0.0 : coord(p, b.edge, master) - b.at;
    for (int k : ks) {
      if (k == master || !free_dof(k, normal)) continue;
      const double c = arm == 0.0 ? 0.0 : (coord(p, b.edge, k) - b.at) / arm;
      if (std::abs(c) < 1e-12) {
        hold(k, normal);
      } else {
        m.ties.push_back({3 * k + normal, 3 * master + normal, c});
        slave[3 * k + normal] = 1;
      }
    }
    if (arm == 0.0 && master >= 0) hold(master, normal);
    // Along the edge: pinned holds, the roller moves the plate as one.
    int first = -1;
    for (int k : ks) {
      if (!free_dof(k, tangent)) continue;
      if (b.holds == SupportKind::pinned) {
        hold(k, tangent);
      } else if (first < 0) {
        first = k;
      } else {
        m.ties.push_back({3 * k + tangent, 3 * first + tangent, 1.0});
        slave[3 * k + tangent] = 1;
      }
    }
  }
}

// A share of an edge load acts at its point on the edge (the tributary segment's centroid),
// not at the particle's centre: the hexagonal packing's odd-row end discs sit a radius inside a
// vertical edge, and an end particle's tributary segment is half a segment to one side. Applied
// at the centre alone, the model's load would differ from the scene's by the couple
// (x_f - x_p) x F (on a cantilever loaded on its end, V r per odd row: the section moments fell
// short of statics by V s / 4). With the couple on the rotation the particle receives exactly
// the scene's force system, so every free body's statics is the scene's (dem/section.h).
void add_load_couple(Model& m, const PointLoad& l) {
  const Particles& p = m.particles;
  const int k = l.particle;
  m.f_ext[3 * k + 2] += (l.x - p.x[k]) * l.fy - (l.y - p.y[k]) * l.fx;
}

void apply_patches(Model& m, const Scene& s) {
  const Particles& p = m.particles;
  for (const PatchLoad& pl : s.patches) {
    const auto& on = p.on(pl.edge);
    std::vector<double> t;
    for (int k : on) t.push_back(coord(p, pl.edge, k));
    const auto w = tributary_stretches(t, s.geometry.edge_length(pl.edge));
    for (size_t q = 0; q < on.size(); ++q) {
      const double a = std::max(w[q].first, pl.lo()), len = std::min(w[q].second, pl.hi()) - a;
      if (len <= 0.0) continue;
      m.f_ext[3 * on[q]] += pl.line_load.x * len;
      m.f_ext[3 * on[q] + 1] += pl.line_load.y * len;
      // Where this share acts (the consistent stress, dem/stress.h): the overlap's centroid.
      const double mid = a + 0.5 * len, W = s.geometry.width, H = s.geometry.height;
      const bool vertical = pl.edge == Edge::left || pl.edge == Edge::right;
      m.loads.push_back({on[q], pl.line_load.x * len, pl.line_load.y * len,
                         vertical ? (pl.edge == Edge::left ? 0.0 : W) : mid,
                         vertical ? mid : (pl.edge == Edge::bottom ? 0.0 : H)});
      add_load_couple(m, m.loads.back());  // at its point on the edge (above)
    }
  }
}

}  // namespace bbm::dem

#include "dem/windows.h"

#include <cmath>
#include <limits>

namespace bbm::dem {

std::vector<Window> comparison_windows(const Model& m) {
  const auto cell = primitive_cell(m);
  return coarse_windows(m, 2.0 * cell[0], 2.0 * cell[1]);
}

std::vector<int> particle_windows(const Model& m, const std::vector<Window>& windows) {
  const Particles& p = m.particles;
  std::vector<int> of(p.size(), -1);
  std::vector<int> own(p.size(), -1);
  for (size_t i = 0; i < windows.size(); ++i) own[windows[i].centre] = static_cast<int>(i);
  std::vector<double> best(p.size(), std::numeric_limits<double>::infinity());
  for (int k = 0; k < p.size(); ++k)
    if (own[k] >= 0) {
      of[k] = own[k];
      best[k] = 0;
    }
  // A bonded neighbour that is a window's centre, the nearest first, then the lowest index.
  auto offer = [&](int k, int other) {
    const int w = own[other];
    if (w < 0 || own[k] >= 0) return;
    const double d = std::hypot(p.x[k] - p.x[other], p.y[k] - p.y[other]);
    if (d < best[k] || (d == best[k] && w < of[k])) {
      best[k] = d;
      of[k] = w;
    }
  };
  for (int b = 0; b < m.bonds.size(); ++b) {
    offer(m.bonds.i[b], m.bonds.j[b]);
    offer(m.bonds.j[b], m.bonds.i[b]);
  }
  return of;
}

}  // namespace bbm::dem

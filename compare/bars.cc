#include "compare/bars.h"

#include <algorithm>
#include <cmath>

#include "dem/section.h"
#include "dem/stress.h"

namespace bbm::compare {

// The cut's rule and sum are dem/section.h's: the bonds and anchors across the split, about
// (x0, yc).
fem::Sampler::Resultants dem_section(const dem::Model& m, const dem::Result& r, double x0,
                                     double yc) {
  const dem::SectionForces f =
      dem::section_forces(m, r.u, r.bonds, dem::section_cut(m, x0, yc));
  fem::Sampler::Resultants out;
  out.N = f.N;
  out.V = f.V;
  out.M = f.M;
  return out;
}

DemBars dem_bars(const dem::Model& m, const dem::Result& r, double energy_error,
                 const WindowedDem& w, const std::map<std::string, int>& window_particles,
                 const std::vector<CutQuestion>& cuts) {
  DemBars out;
  const dem::ForceBars fb = dem::force_bars(m, r, energy_error);
  // Window averages weigh the tiles' stresses by overlap area (>= 0): the same average of the
  // tiles' bars bounds the window's error; txy = (xy + yx) / 2 gets (bar_xy + bar_yx) / 2.
  if (!w.windows.empty()) out.field = dem::window_stress(m, fb.consistent, w.windows);
  for (int k = 0; k < m.particles.size(); ++k)
    out.eq10.push_back({fb.stress.xx[k], fb.stress.yy[k], 0.5 * (fb.stress.xy[k] + fb.stress.yx[k])});
  // An extreme over the body moves by at most the largest bar of its component (its place may
  // move; the value cannot move further).
  const auto largest = [](const std::vector<std::array<double, 3>>& f, int comp) {
    double b = 0;
    for (const auto& v : f) b = std::max(b, v[comp]);
    return b;
  };
  for (const ExtremeSpec& e : extreme_specs()) {
    if (!out.field.empty()) out.metric[e.metric] = largest(out.field, e.comp) * 1e-6;
    out.metric[eq10_name(e.metric)] = largest(out.eq10, e.comp) * 1e-6;
  }
  for (const auto& [name, k] : window_particles)
    if (w.window_of[k] >= 0) out.metric[name] = out.field[w.window_of[k]][0] * 1e-6;
  for (const auto& [name, box] : w.bands)
    out.metric[name] = dem::window_stress(m, fb.consistent, {box}).front()[0] * 1e-6;
  double smax = 0, smin = 0, tmax = 0;
  for (int b = 0; b < m.bonds.size(); ++b) {
    smax = std::max(smax, fb.bonds.sigma_max[b]);
    smin = std::max(smin, fb.bonds.sigma_min[b]);
    tmax = std::max(tmax, fb.bonds.tau[b]);
  }
  out.metric["bond_sigma_max_mpa"] = smax * 1e-6;
  out.metric["bond_sigma_min_mpa"] = smin * 1e-6;
  out.metric["bond_tau_max_mpa"] = tmax * 1e-6;
  out.metric["bonds_broken"] = fb.uncertain_breaks;
  for (const CutQuestion& q : cuts) {
    const dem::SectionBars s = dem::section_bars(m, fb, q.x0, q.yc);
    out.metric[q.metric] = q.moment ? s.M * 1e-3 : s.V * 1e-3;
  }
  return out;
}

std::map<std::string, double> field_error_bars(const DemBars& b, const WindowedDem& w,
                                               const FemFields& fem) {
  std::vector<double> area;
  for (const dem::Window& win : w.windows) area.push_back(win.area());
  std::map<std::string, double> out;
  if (!b.field.empty() && fem.window.size() == b.field.size()) {
    const auto e = relative_field_norms(b.field, fem.window, w.compared, area);
    out["field_l2_rel"] = e[0];
    out["field_max_rel"] = e[1];
  }
  if (fem.disc.size() == b.eq10.size() && w.eq10_compared.size() == b.eq10.size()) {
    const auto e = relative_field_norms(b.eq10, fem.disc, w.eq10_compared, {});
    out["field_l2_rel_eq10"] = e[0];
    out["field_max_rel_eq10"] = e[1];
  }
  return out;
}

}  // namespace bbm::compare

#include "compare/fields.h"

#include "cases/supports.h"
#include "dem/windows.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace bbm::compare {

namespace {
// Values at t of the Lagrange basis through `nodes`.
void basis(const std::vector<double>& nodes, double t, double* out) {
  const size_t n = nodes.size();
  for (size_t a = 0; a < n; ++a) {
    out[a] = 1;
    for (size_t b = 0; b < n; ++b)
      if (b != a) out[a] *= (t - nodes[b]) / (nodes[a] - nodes[b]);
  }
}
constexpr int kMax = 8;
}  // namespace

BoxAverager::BoxAverager(const fem::CellField& f) : f_(f) {
  n_ = static_cast<int>(f.nodes.size());
  // Weights of the field's own Gauss nodes on [0, 1]: sum_a w_a t_a^k = 1 / (k + 1).
  Eigen::MatrixXd V(n_, n_);
  Eigen::VectorXd m(n_);
  for (int k = 0; k < n_; ++k) {
    for (int a = 0; a < n_; ++a) V(k, a) = std::pow(f.nodes[a], k);
    m[k] = 1.0 / (k + 1);
  }
  const Eigen::VectorXd w = V.colPivHouseholderQr().solve(m);
  w_.assign(w.data(), w.data() + n_);
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, h = INFINITY;
  for (const auto& c : f.box) {
    x0 = std::min(x0, c[0]);
    x1 = std::max(x1, c[1]);
    y0 = std::min(y0, c[2]);
    y1 = std::max(y1, c[3]);
    h = std::min({h, c[1] - c[0], c[3] - c[2]});
  }
  gx0_ = x0;
  gy0_ = y0;
  gd_ = std::max(h, std::max(x1 - x0, y1 - y0) / 2048);
  gnx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) / gd_)));
  gny_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) / gd_)));
  buckets_.resize(static_cast<size_t>(gnx_) * gny_);
  for (int c = 0; c < f.cells(); ++c) {
    const auto& b = f.box[c];
    const int i0 = std::clamp(static_cast<int>((b[0] - gx0_) / gd_), 0, gnx_ - 1);
    const int i1 = std::clamp(static_cast<int>((b[1] - gx0_) / gd_ - 1e-9), 0, gnx_ - 1);
    const int j0 = std::clamp(static_cast<int>((b[2] - gy0_) / gd_), 0, gny_ - 1);
    const int j1 = std::clamp(static_cast<int>((b[3] - gy0_) / gd_ - 1e-9), 0, gny_ - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) buckets_[j * gnx_ + i].push_back(c);
  }
  stamp_.assign(f.cells(), -1);
}

std::array<double, 3> BoxAverager::average(double x0, double x1, double y0, double y1) const {
  ++tick_;
  double sum[3] = {0, 0, 0}, area = 0;
  const int i0 = std::clamp(static_cast<int>((x0 - gx0_) / gd_), 0, gnx_ - 1);
  const int i1 = std::clamp(static_cast<int>((x1 - gx0_) / gd_), 0, gnx_ - 1);
  const int j0 = std::clamp(static_cast<int>((y0 - gy0_) / gd_), 0, gny_ - 1);
  const int j1 = std::clamp(static_cast<int>((y1 - gy0_) / gd_), 0, gny_ - 1);
  const int nn = n_ * n_;
  double bx[kMax], by[kMax];
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i)
      for (int c : buckets_[j * gnx_ + i]) {
        if (stamp_[c] == tick_) continue;
        stamp_[c] = tick_;
        const auto& b = f_.box[c];
        const double ox0 = std::max(x0, b[0]), ox1 = std::min(x1, b[1]);
        const double oy0 = std::max(y0, b[2]), oy1 = std::min(y1, b[3]);
        if (!(ox1 > ox0 && oy1 > oy0)) continue;
        const double hx = b[1] - b[0], hy = b[3] - b[2];
        const double* v = &f_.values[static_cast<size_t>(c) * fem::kComponents * nn];
        for (int qy = 0; qy < n_; ++qy) {
          const double y = oy0 + (oy1 - oy0) * f_.nodes[qy];
          basis(f_.nodes, (y - b[2]) / hy, by);
          for (int qx = 0; qx < n_; ++qx) {
            const double x = ox0 + (ox1 - ox0) * f_.nodes[qx];
            basis(f_.nodes, (x - b[0]) / hx, bx);
            const double wq = w_[qx] * w_[qy] * (ox1 - ox0) * (oy1 - oy0);
            for (int k = 0; k < 3; ++k) {
              const double* vk = v + (fem::kSxx + k) * nn;
              double s = 0;
              for (int bb = 0; bb < n_; ++bb) {
                double row = 0;
                for (int a = 0; a < n_; ++a) row += vk[a + n_ * bb] * bx[a];
                s += row * by[bb];
              }
              sum[k] += wq * s;
            }
            area += wq;
          }
        }
      }
  if (!(area > 0)) return {NAN, NAN, NAN};
  return {sum[0] / area, sum[1] / area, sum[2] / area};
}

std::vector<std::pair<double, double>> singular_corners(const Scene& s) {
  const double W = s.geometry.width, H = s.geometry.height;
  auto holds = [&](Edge e) {
    const SupportKind k = s.support(e);
    return k == SupportKind::fixed || k == SupportKind::pinned;
  };
  struct C {
    double x, y;
    Edge a, b;
  };
  const C corners[4] = {{0, 0, Edge::left, Edge::bottom},
                        {W, 0, Edge::right, Edge::bottom},
                        {0, H, Edge::left, Edge::top},
                        {W, H, Edge::right, Edge::top}};
  std::vector<std::pair<double, double>> out;
  for (const C& c : corners)
    if (holds(c.a) != holds(c.b)) out.emplace_back(c.x, c.y);
  return out;
}

std::string eq10_name(const std::string& metric) {
  const size_t at = metric.rfind("_mpa");
  return at == std::string::npos ? metric + "_eq10" : metric.substr(0, at) + "_eq10_mpa";
}

dem::Window fibre_band(const dem::Model& m, int k) {
  const dem::Particles& p = m.particles;
  const auto cell = dem::primitive_cell(m);
  dem::Window w;
  w.centre = k;
  w.x0 = std::max(0.0, p.x[k] - cell[0]);
  w.x1 = std::min(m.body.width, p.x[k] + cell[0]);
  const double depth = std::min(1.5 * cell[1], m.body.height);
  if (p.y[k] <= 0.5 * m.body.height) {
    w.y0 = 0;
    w.y1 = depth;
  } else {
    w.y0 = m.body.height - depth;
    w.y1 = m.body.height;
  }
  return w;
}

WindowedDem windowed_dem(const Scene& s, const dem::Model& m, const dem::Result* r,
                         const std::map<std::string, int>& bands) {
  WindowedDem w;
  const dem::Particles& p = m.particles;
  // Two primitive cells each way (dem/windows.h: the DEM's VTK files show the same windows).
  w.windows = dem::comparison_windows(m);
  if (r) w.field = dem::window_stress(m, r->consistent, w.windows);
  for (const auto& [name, k] : bands) {
    w.bands[name] = fibre_band(m, k);
    if (r) w.band_field[name] = dem::window_stress(m, r->consistent, {w.bands[name]}).front();
  }
  auto corners = singular_corners(s);
  for (const Vec2& q : load_introduction_points(s)) corners.emplace_back(q.x, q.y);  // bearings
  const double keep_out =
      s.compare.corner_exclusion * std::min(s.geometry.width, s.geometry.height);
  auto away = [&](double x, double y) {
    for (const auto& [cx, cy] : corners)
      if (std::hypot(x - cx, y - cy) < keep_out) return false;
    return true;
  };
  w.window_of.assign(p.size(), -1);
  for (size_t i = 0; i < w.windows.size(); ++i) {
    const int k = w.windows[i].centre;
    w.window_of[k] = static_cast<int>(i);
    w.compared.push_back(away(p.x[k], p.y[k]));
  }
  for (int k = 0; r && k < p.size(); ++k) {
    w.eq10.push_back({r->stress.xx[k], r->stress.yy[k], r->stress.txy(k)});
    w.eq10_compared.push_back(away(p.x[k], p.y[k]));
  }
  for (const ExtremeSpec& e : extreme_specs()) {
    w.dem_extreme[e.metric] = locate_extreme(w.field, e);
    w.dem_extreme_eq10[e.metric] = locate_extreme(w.eq10, e);
  }
  return w;
}

void windowed_dem_metrics(const WindowedDem& w, std::map<std::string, double>& out,
                          const std::map<std::string, int>& window_particles) {
  for (const ExtremeSpec& e : extreme_specs()) {
    const int i = w.dem_extreme.at(e.metric), k = w.dem_extreme_eq10.at(e.metric);
    if (i >= 0) out[e.metric] = extreme_value(w.field[i], e) * 1e-6;
    if (k >= 0) out[eq10_name(e.metric)] = extreme_value(w.eq10[k], e) * 1e-6;
  }
  for (const auto& [name, k] : window_particles)
    if (w.window_of[k] >= 0) out[name] = w.field[w.window_of[k]][0] * 1e-6;
  for (const auto& [name, v] : w.band_field) out[name] = v[0] * 1e-6;
}

std::array<double, 2> relative_field_norms(const std::vector<std::array<double, 3>>& err,
                                           const std::vector<std::array<double, 3>>& fem,
                                           const std::vector<char>& use,
                                           const std::vector<double>& weight) {
  double num = 0, den = 0, worst = 0, biggest = 0;
  for (size_t i = 0; i < err.size() && i < fem.size(); ++i) {
    if (!use[i]) continue;
    const auto& d = err[i];
    const double e2 = d[0] * d[0] + d[1] * d[1] + 2 * d[2] * d[2];
    const double f2 = fem[i][0] * fem[i][0] + fem[i][1] * fem[i][1] + 2 * fem[i][2] * fem[i][2];
    const double wt = weight.empty() ? 1.0 : weight[i];
    num += wt * e2;
    den += wt * f2;
    worst = std::max(worst, std::sqrt(e2));
    biggest = std::max(biggest, std::sqrt(f2));
  }
  if (!(den > 0)) return {NAN, NAN};
  return {std::sqrt(num / den), worst / biggest};
}

namespace {
// Relative L2 and max error of `dem` against `fem` over the entries with use[i].
std::array<double, 2> field_error(const std::vector<std::array<double, 3>>& dem,
                                  const std::vector<std::array<double, 3>>& fem,
                                  const std::vector<char>& use, const std::vector<double>& weight) {
  std::vector<std::array<double, 3>> err(dem.size());
  for (size_t i = 0; i < dem.size() && i < fem.size(); ++i)
    err[i] = {dem[i][0] - fem[i][0], dem[i][1] - fem[i][1], dem[i][2] - fem[i][2]};
  return relative_field_norms(err, fem, use, weight);
}
}  // namespace

void windowed_fem_metrics(const WindowedDem& w, const dem::Model& m, const fem::Sampler& smp,
                          const std::map<std::string, int>& window_particles,
                          std::map<std::string, double>& out, FemFields& fields) {
  const dem::Particles& p = m.particles;
  const BoxAverager avg(smp.field());
  fields.window.resize(w.windows.size());
  std::vector<double> area(w.windows.size());
  for (size_t i = 0; i < w.windows.size(); ++i) {
    const dem::Window& b = w.windows[i];
    fields.window[i] = avg.average(b.x0, b.x1, b.y0, b.y1);
    area[i] = b.area();
  }
  fields.disc.resize(p.size());
  for (int k = 0; k < p.size(); ++k) fields.disc[k] = smp.disc_average(p.x[k], p.y[k], p.r[k]);
  for (const ExtremeSpec& e : extreme_specs()) {
    const int i = locate_extreme(fields.window, e), k = locate_extreme(fields.disc, e);
    if (i >= 0) out[e.metric] = extreme_value(fields.window[i], e) * 1e-6;
    if (k >= 0) out[eq10_name(e.metric)] = extreme_value(fields.disc[k], e) * 1e-6;
    const int di = w.dem_extreme.at(e.metric), dk = w.dem_extreme_eq10.at(e.metric);
    if (di >= 0 && !w.field.empty()) out["fem_at_dem_" + std::string(e.metric)] = extreme_value(fields.window[di], e) * 1e-6;
    if (dk >= 0) out["fem_at_dem_" + eq10_name(e.metric)] = extreme_value(fields.disc[dk], e) * 1e-6;
  }
  for (const auto& [name, k] : window_particles)
    if (w.window_of[k] >= 0) out[name] = fields.window[w.window_of[k]][0] * 1e-6;
  for (const auto& [name, b] : w.bands) out[name] = avg.average(b.x0, b.x1, b.y0, b.y1)[0] * 1e-6;
  if (w.field.empty()) return;  // no DEM answers (--only fem, or a run that blew up)
  const auto win = field_error(w.field, fields.window, w.compared, area);
  const auto disc = field_error(w.eq10, fields.disc, w.eq10_compared, {});
  out["cmp_field_l2_rel"] = win[0];
  out["cmp_field_max_rel"] = win[1];
  out["cmp_field_l2_rel_eq10"] = disc[0];
  out["cmp_field_max_rel_eq10"] = disc[1];
}

std::vector<PairedExtreme> paired_extremes(const WindowedDem& w, const dem::Model& m,
                                           const FemFields& fem, bool eq10, double fem_rel) {
  const dem::Particles& p = m.particles;
  const auto& dem_field = eq10 ? w.eq10 : w.field;
  const auto& fem_field = eq10 ? fem.disc : fem.window;
  // The particle an entry of the field stands for (a window's centre, or the particle itself).
  auto particle = [&](int i) { return eq10 ? i : w.windows[i].centre; };
  auto where = [&](int i) {
    Location l;
    if (i < 0) return l;
    l.particle = particle(i);
    l.x = p.x[l.particle];
    l.y = p.y[l.particle];
    return l;
  };
  std::vector<PairedExtreme> out;
  if (fem_field.size() != dem_field.size()) return out;
  for (const ExtremeSpec& e : extreme_specs()) {
    PairedExtreme x;
    x.metric = eq10 ? eq10_name(e.metric) : e.metric;
    const int di = (eq10 ? w.dem_extreme_eq10 : w.dem_extreme).at(e.metric);
    const int fi = locate_extreme(fem_field, e);
    if (di < 0 || fi < 0) continue;
    x.dem_at = where(di);
    x.fem_at = where(fi);
    x.dem = extreme_value(dem_field[di], e) * 1e-6;
    x.fem = extreme_value(fem_field[fi], e) * 1e-6;
    x.fem_at_dem = extreme_value(fem_field[di], e) * 1e-6;
    x.dem_at_fem = extreme_value(dem_field[fi], e) * 1e-6;
    x.same_place = same_place(x, fem_rel);
    out.push_back(x);
  }
  return out;
}

}  // namespace bbm::compare

// Questions asked of a solved FEM field, and the convergence bookkeeping. No deal.II here.
#include <algorithm>
#include <cmath>
#include <limits>

#include "fem_reference/fem.h"

namespace bbm::fem {

Lame lame(double E, double nu, bool plane_strain) {
  Lame l;
  l.mu = E / (2.0 * (1.0 + nu));
  l.lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
  // Plane stress (sigma_zz = 0) eliminates eps_zz: lambda* = 2 lambda mu / (lambda + 2 mu).
  if (!plane_strain) l.lambda = 2.0 * l.lambda * l.mu / (l.lambda + 2.0 * l.mu);
  return l;
}

namespace {

// Gauss-Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
void gauss01(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double pk = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = pk;
      }
      if (n == 1) p1 = z, p0 = 1;
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);
  }
}

struct GaussTable {
  std::vector<double> x, w;
  explicit GaussTable(int n) { gauss01(n, x, w); }
};

void lagrange(const std::vector<double>& nodes, double t, double* out) {
  const int n = static_cast<int>(nodes.size());
  for (int a = 0; a < n; ++a) {
    double v = 1;
    for (int b = 0; b < n; ++b)
      if (b != a) v *= (t - nodes[b]) / (nodes[a] - nodes[b]);
    out[a] = v;
  }
}

constexpr int kMaxNodes = 8;

}  // namespace

Sampler::Sampler(CellField field, double thickness) : f_(std::move(field)), b_(thickness) {
  if (f_.box.empty()) return;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, hmin = INFINITY;
  for (const auto& c : f_.box) {
    x0 = std::min(x0, c[0]);
    x1 = std::max(x1, c[1]);
    y0 = std::min(y0, c[2]);
    y1 = std::max(y1, c[3]);
    hmin = std::min({hmin, c[1] - c[0], c[3] - c[2]});
  }
  gx0_ = x0;
  gy0_ = y0;
  gnx_ = std::max(1, std::min(4096, static_cast<int>((x1 - x0) / hmin)));
  gny_ = std::max(1, std::min(4096, static_cast<int>((y1 - y0) / hmin)));
  gdx_ = (x1 - x0) / gnx_;
  gdy_ = (y1 - y0) / gny_;
  buckets_.assign(static_cast<size_t>(gnx_) * gny_, {});
  for (int c = 0; c < f_.cells(); ++c) {
    const auto& b = f_.box[c];
    const double e = 1e-9 * std::max(gdx_, gdy_);
    const int i0 = std::max(0, static_cast<int>((b[0] - e - gx0_) / gdx_));
    const int i1 = std::min(gnx_ - 1, static_cast<int>((b[1] + e - gx0_) / gdx_));
    const int j0 = std::max(0, static_cast<int>((b[2] - e - gy0_) / gdy_));
    const int j1 = std::min(gny_ - 1, static_cast<int>((b[3] + e - gy0_) / gdy_));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) buckets_[static_cast<size_t>(j) * gnx_ + i].push_back(c);
  }
}

std::vector<int> Sampler::cells_near(double x0, double x1, double y0, double y1) const {
  std::vector<int> out;
  if (buckets_.empty()) return out;
  const double e = 1e-9 * std::max(gdx_, gdy_);
  const int i0 = std::max(0, static_cast<int>(std::floor((x0 - e - gx0_) / gdx_)));
  const int i1 = std::min(gnx_ - 1, static_cast<int>(std::floor((x1 + e - gx0_) / gdx_)));
  const int j0 = std::max(0, static_cast<int>(std::floor((y0 - e - gy0_) / gdy_)));
  const int j1 = std::min(gny_ - 1, static_cast<int>(std::floor((y1 + e - gy0_) / gdy_)));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i)
      for (int c : buckets_[static_cast<size_t>(j) * gnx_ + i]) {
        const auto& b = f_.box[c];
        if (b[1] >= x0 - e && b[0] <= x1 + e && b[3] >= y0 - e && b[2] <= y1 + e)
          out.push_back(c);
      }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

double Sampler::interp(int cell, int comp, double xi, double eta) const {
  const int n = f_.degree + 1;
  double lx[kMaxNodes], ly[kMaxNodes];
  lagrange(f_.nodes, xi, lx);
  lagrange(f_.nodes, eta, ly);
  const double* v = &f_.values[(static_cast<size_t>(cell) * kComponents + comp) * n * n];
  double s = 0;
  for (int b = 0; b < n; ++b) {
    double row = 0;
    for (int a = 0; a < n; ++a) row += v[a + n * b] * lx[a];
    s += row * ly[b];
  }
  return s;
}

std::array<double, 2> Sampler::displacement(double x, double y) const {
  const std::vector<int> cells = cells_near(x, x, y, y);
  std::array<double, 2> u{0, 0};
  if (cells.empty()) return {NAN, NAN};
  for (int c : cells) {
    const auto& b = f_.box[c];
    const double xi = (x - b[0]) / (b[1] - b[0]), eta = (y - b[2]) / (b[3] - b[2]);
    u[0] += interp(c, kUx, xi, eta);
    u[1] += interp(c, kUy, xi, eta);
  }
  u[0] /= cells.size();
  u[1] /= cells.size();
  return u;
}

std::array<double, 3> Sampler::stress(double x, double y) const {
  const std::vector<int> cells = cells_near(x, x, y, y);
  std::array<double, 3> s{0, 0, 0};
  if (cells.empty()) return {NAN, NAN, NAN};
  for (int c : cells) {
    const auto& b = f_.box[c];
    const double xi = (x - b[0]) / (b[1] - b[0]), eta = (y - b[2]) / (b[3] - b[2]);
    for (int k = 0; k < 3; ++k) s[k] += interp(c, kSxx + k, xi, eta);
  }
  for (double& v : s) v /= cells.size();
  return s;
}

std::array<double, 3> Sampler::disc_average(double cx, double cy, double r, double* area) const {
  static const GaussTable gt(10);
  const int n = f_.degree + 1;
  std::array<double, 3> sum{0, 0, 0};
  double A = 0;
  for (int c : cells_near(cx - r, cx + r, cy - r, cy + r)) {
    const auto& b = f_.box[c];
    const double xa = std::max(b[0], cx - r), xb = std::min(b[1], cx + r);
    if (!(xb > xa)) continue;
    // Pieces in theta, x = cx + r sin(theta): the chord half-length r cos(theta) is smooth in
    // theta, and a new piece starts where the circle crosses y = y0 or y = y1.
    double th[6] = {std::asin(std::clamp((xa - cx) / r, -1.0, 1.0)),
                    std::asin(std::clamp((xb - cx) / r, -1.0, 1.0))};
    int nth = 2;
    for (double yb : {b[2], b[3]}) {
      const double d = yb - cy;
      if (std::abs(d) >= r) continue;
      const double t = std::acos(std::abs(d) / r);  // |x - cx| = r sin(t) where the chord ends
      for (double cand : {t, -t})
        if (cand > th[0] && cand < th[1]) th[nth++] = cand;
    }
    std::sort(th, th + nth);
    double lx[kMaxNodes], ly[kMaxNodes];
    for (int q = 0; q + 1 < nth; ++q) {
      const double t0 = th[q], t1 = th[q + 1];
      if (!(t1 > t0)) continue;
      for (size_t g = 0; g < gt.x.size(); ++g) {
        const double t = t0 + (t1 - t0) * gt.x[g];
        const double x = cx + r * std::sin(t), half = r * std::cos(t);
        const double wx = gt.w[g] * (t1 - t0) * r * std::cos(t);  // dx = r cos(t) dt
        const double ylo = std::max(b[2], cy - half), yhi = std::min(b[3], cy + half);
        if (!(yhi > ylo)) continue;
        lagrange(f_.nodes, (x - b[0]) / (b[1] - b[0]), lx);
        // The integrand is a polynomial of degree p in y: n = p + 1 Gauss points are exact.
        static thread_local GaussTable gyn(1);
        if (static_cast<int>(gyn.x.size()) != n) gyn = GaussTable(n);
        for (int k = 0; k < n; ++k) {
          const double y = ylo + (yhi - ylo) * gyn.x[k];
          const double w = wx * gyn.w[k] * (yhi - ylo);
          lagrange(f_.nodes, (y - b[2]) / (b[3] - b[2]), ly);
          A += w;
          for (int comp = 0; comp < 3; ++comp) {
            const double* v =
                &f_.values[(static_cast<size_t>(c) * kComponents + kSxx + comp) * n * n];
            double s = 0;
            for (int bb = 0; bb < n; ++bb) {
              double row = 0;
              for (int a = 0; a < n; ++a) row += v[a + n * bb] * lx[a];
              s += row * ly[bb];
            }
            sum[comp] += w * s;
          }
        }
      }
    }
  }
  if (area) *area = A;
  if (!(A > 0)) return {NAN, NAN, NAN};
  for (double& v : sum) v /= A;
  return sum;
}

Sampler::Extremes Sampler::extremes() const {
  Extremes e;
  e.sx_max = -INFINITY;
  e.sx_min = INFINITY;
  const int n = f_.degree + 1;
  for (int c = 0; c < f_.cells(); ++c) {
    const auto& b = f_.box[c];
    // Strictly larger only: the first point that holds an extreme keeps it, so the location is
    // a deterministic function of the field.
    auto visit = [&](double xi, double eta, double uy, double sxx, double sxy) {
      const Location at{b[0] + xi * (b[1] - b[0]), b[2] + eta * (b[3] - b[2]), -1};
      if (std::abs(uy) > e.uy_abs_max) e.uy_abs_max = std::abs(uy), e.at_uy = at;
      if (sxx > e.sx_max) e.sx_max = sxx, e.at_sx_max = at;
      if (sxx < e.sx_min) e.sx_min = sxx, e.at_sx_min = at;
      if (std::abs(sxy) > e.txy_abs_max) e.txy_abs_max = std::abs(sxy), e.at_txy = at;
    };
    const double* v = &f_.values[static_cast<size_t>(c) * kComponents * n * n];
    for (int q = 0; q < n * n; ++q)
      visit(f_.nodes[q % n], f_.nodes[q / n], v[kUy * n * n + q], v[kSxx * n * n + q],
            v[kSxy * n * n + q]);
    for (double xi : {0.0, 1.0})
      for (double eta : {0.0, 1.0})
        visit(xi, eta, interp(c, kUy, xi, eta), interp(c, kSxx, xi, eta),
              interp(c, kSxy, xi, eta));
  }
  return e;
}

Sampler::Resultants Sampler::section_at_x(double x) const {
  static thread_local GaussTable g(1);
  const int n = f_.degree + 1;
  if (static_cast<int>(g.x.size()) != n + 1) g = GaussTable(n + 1);
  double ymin = INFINITY, ymax = -INFINITY;
  for (const auto& b : f_.box) {
    ymin = std::min(ymin, b[2]);
    ymax = std::max(ymax, b[3]);
  }
  const double yc = 0.5 * (ymin + ymax);
  // Two partitions of the cut, cells to its left (x0 < x <= x1) and to its right
  // (x0 <= x < x1); on a cell edge they differ, and the mean is taken.
  Resultants side[2];
  int used[2] = {0, 0};
  const std::vector<int> cells = cells_near(x, x, ymin, ymax);
  for (int s = 0; s < 2; ++s)
    for (int c : cells) {
      const auto& b = f_.box[c];
      const bool in = s == 0 ? (b[0] < x && x <= b[1]) : (b[0] <= x && x < b[1]);
      if (!in) continue;
      ++used[s];
      const double xi = (x - b[0]) / (b[1] - b[0]);
      for (size_t k = 0; k < g.x.size(); ++k) {
        const double eta = g.x[k], y = b[2] + eta * (b[3] - b[2]);
        const double w = g.w[k] * (b[3] - b[2]) * b_;
        const double sxx = interp(c, kSxx, xi, eta), sxy = interp(c, kSxy, xi, eta);
        side[s].N += w * sxx;
        side[s].V += w * sxy;
        side[s].M -= w * sxx * (y - yc);
      }
    }
  Resultants out;
  int sides = 0;
  for (int s = 0; s < 2; ++s)
    if (used[s]) {
      out.N += side[s].N;
      out.V += side[s].V;
      out.M += side[s].M;
      ++sides;
    }
  if (sides == 0) return {NAN, NAN, NAN};
  out.N /= sides;
  out.V /= sides;
  out.M /= sides;
  return out;
}

double Sampler::mean_uy_along(double y) const {
  static thread_local GaussTable g(1);
  const int n = f_.degree + 1;
  if (static_cast<int>(g.x.size()) != n + 1) g = GaussTable(n + 1);
  double xmin = INFINITY, xmax = -INFINITY;
  for (const auto& b : f_.box) {
    xmin = std::min(xmin, b[0]);
    xmax = std::max(xmax, b[1]);
  }
  double total[2] = {0, 0};
  int used[2] = {0, 0};
  const std::vector<int> cells = cells_near(xmin, xmax, y, y);
  for (int s = 0; s < 2; ++s)
    for (int c : cells) {
      const auto& b = f_.box[c];
      const bool in = s == 0 ? (b[2] < y && y <= b[3]) : (b[2] <= y && y < b[3]);
      if (!in) continue;
      ++used[s];
      const double eta = (y - b[2]) / (b[3] - b[2]);
      for (size_t k = 0; k < g.x.size(); ++k)
        total[s] += g.w[k] * (b[1] - b[0]) * interp(c, kUy, g.x[k], eta);
    }
  double sum = 0;
  int sides = 0;
  for (int s = 0; s < 2; ++s)
    if (used[s]) {
      sum += total[s];
      ++sides;
    }
  return sides ? sum / sides / (xmax - xmin) : NAN;
}

double Sampler::cell_size_at(double x, double y) const {
  double h = INFINITY;
  for (int c : cells_near(x, x, y, y)) {
    const auto& b = f_.box[c];
    h = std::min({h, b[1] - b[0], b[3] - b[2]});
  }
  return std::isfinite(h) ? h : NAN;
}

namespace {

// The cells' extent, and the narrowest cell's width.
struct Extent {
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY, hmin = INFINITY;
};

Extent extent_of(const CellField& f) {
  Extent e;
  for (const auto& b : f.box) {
    e.xmin = std::min(e.xmin, b[0]);
    e.xmax = std::max(e.xmax, b[1]);
    e.ymin = std::min(e.ymin, b[2]);
    e.ymax = std::max(e.ymax, b[3]);
    e.hmin = std::min(e.hmin, b[1] - b[0]);
  }
  return e;
}

}  // namespace

// section_balanced's cut: the line x, the edge loads, the body's height and mid-height, the
// tolerance of a cell edge, and the Gauss points.
struct Sampler::Cut {
  double x;
  Vec2 q_top, q_bottom;
  double ymin, ymax, yc, eps;
  const GaussTable& g;
};

// A column of cells [xa, xb] (empty while xb <= xa).
struct Sampler::Column {
  double xa = INFINITY, xb = -INFINITY;
};

// The column left of the cut (side 0: x0 < x <= x1) or right of it (side 1: x0 <= x < x1).
Sampler::Column Sampler::column_at(const Cut& cut, int s) const {
  const double x = cut.x, eps = cut.eps, ymin = cut.ymin, ymax = cut.ymax;
  Column col;
  double &xa = col.xa, &xb = col.xb;
  for (int c : cells_near(x, x, ymin, ymax)) {
    const auto& b = f_.box[c];
    const bool in = s == 0 ? (b[0] < x - eps && x <= b[1] + eps)
                           : (b[0] - eps <= x && x < b[1] - eps);
    if (!in) continue;
    xa = std::min(xa, b[0]);
    xb = std::max(xb, b[1]);
  }
  if (!(xb > xa)) return col;
  // Widen until no cell straddles xa or xb (hanging nodes of an adaptive mesh): chi must be
  // a polynomial on every cell for the identity to be the discrete equilibrium.
  for (bool changed = true; changed;) {
    changed = false;
    for (int c : cells_near(xa, xb, ymin, ymax)) {
      const auto& b = f_.box[c];
      if (b[0] < xa - eps && b[1] > xa + eps) xa = b[0], changed = true;
      if (b[0] < xb - eps && b[1] > xb + eps) xb = b[1], changed = true;
    }
  }
  return col;
}

// The weak-form resultants over the column: the column average of sigma e_x and its moment,
// and the statics of the edge loads inside it.
Sampler::Resultants Sampler::column_resultants(const Cut& cut, const Column& col) const {
  const double x = cut.x, eps = cut.eps, ymin = cut.ymin, ymax = cut.ymax, yc = cut.yc;
  const double xa = col.xa, xb = col.xb;
  const GaussTable& g = cut.g;
  const double D = xb - xa, xm = 0.5 * (xa + xb);
  Resultants r;
  for (int c : cells_near(xa, xb, ymin, ymax)) {
    const auto& b = f_.box[c];
    if (b[0] < xa - eps || b[1] > xb + eps || !(b[1] - b[0] > eps)) continue;
    for (size_t i = 0; i < g.x.size(); ++i)
      for (size_t j = 0; j < g.x.size(); ++j) {
        const double X = b[0] + g.x[i] * (b[1] - b[0]), Y = b[2] + g.x[j] * (b[3] - b[2]);
        const double w = g.w[i] * g.w[j] * (b[1] - b[0]) * (b[3] - b[2]) * b_ / D;
        const double sxx = interp(c, kSxx, g.x[i], g.x[j]), sxy = interp(c, kSxy, g.x[i], g.x[j]);
        r.N += w * sxx;
        r.V += w * sxy;
        r.M += w * (-sxx * (Y - yc) + sxy * (X - x));
      }
  }
  // Loads on the top and bottom edges inside the column: the cut's statics takes those right
  // of x whole, the identity takes them weighted by chi; the difference, for uniform q:
  //   force  q (xm - x),
  //   moment -q_x (y_e - yc) (xm - x) + q_y ((xb - x)^2 / 2 - D^2 / 3 + (x - xa) D / 2).
  for (const auto& [q, ye] : {std::pair{cut.q_top, ymax}, std::pair{cut.q_bottom, ymin}}) {
    r.N += q.x * (xm - x);
    r.V += q.y * (xm - x);
    r.M += -q.x * (ye - yc) * (xm - x) +
           q.y * (0.5 * (xb - x) * (xb - x) - D * D / 3.0 + 0.5 * (x - xa) * D);
  }
  return r;
}

Sampler::Resultants Sampler::section_balanced(double x, Vec2 q_top, Vec2 q_bottom) const {
  static thread_local GaussTable g(1);
  const int n = f_.degree + 1;
  // sigma in Q_p times (y - yc) or (x - x0): degree p + 1 per direction, exact with p + 2 points.
  if (static_cast<int>(g.x.size()) != n + 1) g = GaussTable(n + 1);
  const Extent e = extent_of(f_);
  const double yc = 0.5 * (e.ymin + e.ymax), eps = 1e-9 * e.hmin;
  const Cut cut{x, q_top, q_bottom, e.ymin, e.ymax, yc, eps, g};
  // The column left of the cut (x0 < x <= x1) and the one right of it (x0 <= x < x1): the same
  // column for a cut inside a cell; on a cell edge both identities hold and their mean is
  // taken, as section_at_x does.
  Resultants side[2];
  double done[2][2] = {{NAN, NAN}, {NAN, NAN}};
  int sides = 0;
  for (int s = 0; s < 2; ++s) {
    const Column col = column_at(cut, s);
    const double xa = col.xa, xb = col.xb;
    if (!(xb > xa)) continue;
    if (s == 1 && std::abs(xa - done[0][0]) <= eps && std::abs(xb - done[0][1]) <= eps) {
      continue;  // the same column as the left one: counted once
    }
    done[s][0] = xa;
    done[s][1] = xb;
    side[s] = column_resultants(cut, col);
    ++sides;
  }
  if (sides == 0) return {NAN, NAN, NAN};
  Resultants out;
  for (int s = 0; s < 2; ++s)
    if (std::isfinite(done[s][0])) {
      out.N += side[s].N / sides;
      out.V += side[s].V / sides;
      out.M += side[s].M / sides;
    }
  return out;
}

}  // namespace bbm::fem

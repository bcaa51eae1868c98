#include "compare/report/failure_svg.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bbm::compare::failure {

namespace {
const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                          "#e377c2", "#7f7f7f"};

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}
}  // namespace

std::string svg_plots(const std::vector<SvgPlot>& plots) {
  const double pw = 420, ph = 320, ml = 70, mr = 20, mt = 30, mb = 50;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << pw * plots.size() << "\" height=\""
    << ph + 20 * 4 << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (size_t k = 0; k < plots.size(); ++k) {
    const SvgPlot& p = plots[k];
    const double x0 = k * pw + ml, x1 = (k + 1) * pw - mr, y0 = mt, y1 = ph - mb;
    auto tx = [&](double v) { return p.logx ? std::log10(v) : v; };
    auto ty = [&](double v) { return p.logy ? std::log10(v) : v; };
    auto ok = [&](double x, double y) {
      return std::isfinite(x) && std::isfinite(y) && (!p.logx || x > 0) && (!p.logy || y > 0);
    };
    double a = INFINITY, b = -INFINITY, c = INFINITY, d = -INFINITY;
    for (const SvgSeries& s : p.series)
      for (size_t i = 0; i < s.x.size(); ++i)
        if (ok(s.x[i], s.y[i])) {
          a = std::min(a, tx(s.x[i])), b = std::max(b, tx(s.x[i]));
          c = std::min(c, ty(s.y[i])), d = std::max(d, ty(s.y[i]));
        }
    if (!(a < INFINITY)) a = 0, b = 1, c = 0, d = 1;
    if (b - a < 1e-12) a -= 0.5, b += 0.5;
    if (d - c < 1e-12) c -= 0.5, d += 0.5;
    const double px = 0.05 * (b - a), py = 0.05 * (d - c);
    a -= px, b += px, c -= py, d += py;
    auto X = [&](double v) { return x0 + (tx(v) - a) / (b - a) * (x1 - x0); };
    auto Y = [&](double v) { return y1 - (ty(v) - c) / (d - c) * (y1 - y0); };
    o << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << x1 - x0 << "\" height=\""
      << y1 - y0 << "\" fill=\"none\" stroke=\"black\"/>\n";
    o << "<text x=\"" << (x0 + x1) / 2 << "\" y=\"18\" text-anchor=\"middle\" font-size=\"12\">"
      << esc(p.title) << "</text>\n";
    o << "<text x=\"" << (x0 + x1) / 2 << "\" y=\"" << ph - 12
      << "\" text-anchor=\"middle\">" << esc(p.xlabel) << "</text>\n";
    o << "<text transform=\"translate(" << k * pw + 14 << "," << (y0 + y1) / 2
      << ") rotate(-90)\" text-anchor=\"middle\">" << esc(p.ylabel) << "</text>\n";
    // Ticks at the ends and the middle of each axis, in data units.
    for (double f : {0.0, 0.5, 1.0}) {
      const double vx = a + px + f * (b - a - 2 * px), vy = c + py + f * (d - c - 2 * py);
      const double dx = p.logx ? std::pow(10.0, vx) : vx, dy = p.logy ? std::pow(10.0, vy) : vy;
      o << "<text x=\"" << X(dx) << "\" y=\"" << y1 + 14 << "\" text-anchor=\"middle\">"
        << num(dx) << "</text>\n";
      o << "<text x=\"" << x0 - 4 << "\" y=\"" << Y(dy) + 4 << "\" text-anchor=\"end\">"
        << num(dy) << "</text>\n";
    }
    for (size_t si = 0; si < p.series.size(); ++si) {
      const SvgSeries& s = p.series[si];
      const char* col = kColours[si % 8];
      std::ostringstream pts;
      for (size_t i = 0; i < s.x.size(); ++i)
        if (ok(s.x[i], s.y[i])) {
          pts << X(s.x[i]) << "," << Y(s.y[i]) << " ";
          o << "<circle cx=\"" << X(s.x[i]) << "\" cy=\"" << Y(s.y[i]) << "\" r=\"2.5\" fill=\""
            << col << "\"/>\n";
        }
      o << "<polyline points=\"" << pts.str() << "\" fill=\"none\" stroke=\"" << col << "\""
        << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
      o << "<text x=\"" << k * pw + ml << "\" y=\"" << ph + 14 * (si % 6) + 4 + 20 * (si / 6)
        << "\" fill=\"" << col << "\">" << esc(s.label) << "</text>\n";
    }
  }
  o << "</svg>\n";
  return o.str();
}

std::string svg_maps(const std::vector<SvgMap>& maps, const std::string& legend) {
  const double cw = 52, rh = 24, ml = 130, mt = 40;
  double width = 0, height = 0;
  for (const SvgMap& m : maps) {
    width += ml + cw * m.columns.size() + 20;
    height = std::max(height, mt + rh * m.rows.size() + 50);
  }
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\""
    << height + 20 << "\" font-family=\"sans-serif\" font-size=\"10\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  double left = 0;
  for (const SvgMap& m : maps) {
    const double x0 = left + ml;
    o << "<text x=\"" << x0 << "\" y=\"16\" font-size=\"12\">" << esc(m.title) << "</text>\n";
    for (size_t r = 0; r < m.rows.size(); ++r) {
      const double y = mt + rh * r;
      o << "<text x=\"" << x0 - 4 << "\" y=\"" << y + rh * 0.65 << "\" text-anchor=\"end\">"
        << esc(m.rows[r]) << "</text>\n";
      for (size_t c = 0; c < m.columns.size(); ++c) {
        const double x = x0 + cw * c;
        o << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << cw << "\" height=\"" << rh
          << "\" fill=\"" << m.fill[r][c] << "\" stroke=\"white\"/>\n";
        o << "<text x=\"" << x + cw / 2 << "\" y=\"" << y + rh * 0.65
          << "\" text-anchor=\"middle\">" << esc(m.text[r][c]) << "</text>\n";
      }
    }
    const double yb = mt + rh * m.rows.size();
    for (size_t c = 0; c < m.columns.size(); ++c)
      o << "<text x=\"" << x0 + cw * (c + 0.5) << "\" y=\"" << yb + 14
        << "\" text-anchor=\"middle\">" << esc(m.columns[c]) << "</text>\n";
    o << "<text x=\"" << x0 + cw * m.columns.size() / 2 << "\" y=\"" << yb + 30
      << "\" text-anchor=\"middle\">" << esc(m.xlabel) << "</text>\n";
    if (m.line_after_column >= 0) {
      const double x = x0 + cw * m.line_after_column;
      o << "<line x1=\"" << x << "\" y1=\"" << mt - 6 << "\" x2=\"" << x << "\" y2=\"" << yb
        << "\" stroke=\"black\" stroke-width=\"2\" stroke-dasharray=\"6,3\"/>\n"
        << "<text x=\"" << x + 3 << "\" y=\"" << mt - 8 << "\">" << esc(m.line_label)
        << "</text>\n";
    }
    left += ml + cw * m.columns.size() + 20;
  }
  o << "<text x=\"10\" y=\"" << height + 10 << "\">" << esc(legend) << "</text>\n</svg>\n";
  return o.str();
}

}  // namespace bbm::compare::failure

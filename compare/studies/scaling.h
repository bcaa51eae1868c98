// The two statistics the study (compare/studies/study.cc, study_report.cc) and the growth benchmark
// (tests/bench_growth.cc) share: the median of repeated timings and the exponent a of t ~ c n^a
// by least squares in log-log. Header-only, so that a benchmark linking only the DEM can use it.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace bbm::compare {

// The median (the mean of the middle two for an even count); NaN for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Slope of ln y against ln x over the points (x, y), all of them positive; NaN when the x are
// all equal or there are fewer than two points.
inline double loglog_slope(const std::vector<std::pair<double, double>>& pts) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(pts.size());
  for (const auto& [x, y] : pts) {
    const double lx = std::log(x), ly = std::log(y);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double den = n * sxx - sx * sx;
  return pts.size() >= 2 && den > 0 ? (n * sxy - sx * sy) / den : NAN;
}

}  // namespace bbm::compare

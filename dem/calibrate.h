// Calibration of the bond height coefficient lambda on the axial column (paper section 3).
#pragma once

#include <vector>

#include "cases/scene.h"

namespace bbm::dem {

// d / d_a = a lambda^b (eq. 12), fitted by linear least squares in log space:
// ln(d/d_a) = ln a + b ln lambda. r2 is the coefficient of determination of that log-space fit
// (the paper does not say which space it fitted in; for mesh 1 the law is exact in both).
struct PowerFit {
  double a = 0.0, b = 0.0, r2 = 0.0;
  // Lambda at which the fit gives d/d_a = 1: a lambda*^b = 1, so lambda* = a^(-1/b)
  // (Table 2's last column).
  double lambda_star() const;
};
PowerFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y);

struct Calibration {
  std::vector<double> lambdas, ratios, dy_mm;  // d_y = |mean top-edge u_y|, ratio = d_y / d_a
  PowerFit fit;
  double lambda_star_fit = 0.0;   // a^(-1/b)
  double lambda_star_root = 0.0;  // ratio(lambda) = 1 solved on the static model itself
  int root_solves = 0;            // static solves the root find took
  double d_a_mm = 0.0;            // F l / (E A), eq. (11)
  int particles = 0, bonds = 0;
  double wall_s = 0.0;
};

// d_y / d_a of the column for one lambda (one static solve).
double axial_ratio(const Scene& scene, double lambda);

// Solve the column for each lambda, fit eq. (12), and find lambda* by a root find
// (Illinois false position on ln ratio against ln lambda, which is nearly linear).
Calibration calibrate(const Scene& scene, const std::vector<double>& lambdas);

}  // namespace bbm::dem

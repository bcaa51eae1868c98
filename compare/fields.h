// Coarse-grained stress fields compared the same way in both methods (dem/README.md,
// "Windows"): the DEM's consistent stress summed over a window of the packing's primitive cell,
// the FEM stress averaged over the same window (integrated exactly from the CellField: on each
// cell the FE stress is the Q_p interpolant through its (p+1)^2 Gauss points, and a (p+1)-point
// Gauss rule on the overlap integrates it exactly).
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "compare/extremes.h"
#include "dem/model.h"
#include "fem_reference/fem.h"

namespace bbm::compare {

class BoxAverager {
 public:
  explicit BoxAverager(const fem::CellField& f);
  // Mean (sigma_xx, sigma_yy, tau_xy) over [x0, x1] x [y0, y1] (inside the meshed body).
  std::array<double, 3> average(double x0, double x1, double y0, double y1) const;

 private:
  const fem::CellField& f_;
  int n_ = 1;                      // points per direction, p + 1
  std::vector<double> w_;          // weights of f_.nodes on [0, 1]
  double gx0_ = 0, gy0_ = 0, gd_ = 1;
  int gnx_ = 1, gny_ = 1;
  std::vector<std::vector<int>> buckets_;
  mutable std::vector<int> stamp_;
  mutable int tick_ = 0;
};

// Corners where an edge that holds both translations meets one that does not: plane
// elasticity is singular there.
std::vector<std::pair<double, double>> singular_corners(const Scene& s);

// "sx_max_mpa" -> "sx_max_eq10_mpa": the same question of eq. (10) as printed (DEM per particle)
// against the FEM averaged over the same disc.
std::string eq10_name(const std::string& metric);

// The DEM side of the coarse-grained comparison, fixed before the FEM study (dem/README.md,
// "Windows"): the windows, the DEM's consistent stress on them, which of them the field errors
// use (centre away from singular corners and load introduction points), and the same for
// eq. (10) per particle.
struct WindowedDem {
  std::vector<dem::Window> windows;
  std::vector<std::array<double, 3>> field;      // consistent stress per window [Pa]
  std::vector<char> compared;                    // windows the field errors use
  std::vector<int> window_of;                    // particle -> its window (-1: none)
  std::vector<std::array<double, 3>> eq10;       // eq. (10) per particle [Pa]
  std::vector<char> eq10_compared;               // particles the eq. (10) field error uses
  std::map<std::string, int> dem_extreme, dem_extreme_eq10;  // metric -> window / particle
  // Named boxes asked of both methods besides the windows (the fibre bands, below).
  std::map<std::string, dem::Window> bands;
  std::map<std::string, std::array<double, 3>> band_field;  // DEM consistent stress [Pa]
};
// `r` may be null (no DEM answers: --only fem, a run that blew up): the windows only.
// `bands`: name -> edge particle of the largest kind, whose fibre band is asked (fibre_band).
WindowedDem windowed_dem(const Scene& s, const dem::Model& m, const dem::Result* r,
                         const std::map<std::string, int>& bands = {});

// The fibre band of an edge particle k (dem/README.md, "Windows", "The fibre band"): the box
// two primitive cells wide centred on k, from the edge it is on (bottom or top) 1.5 row pitches
// into the body: the edge row's tiles and the whole tiles of the next row. The section policy
// moves delta of section from the edge rows' bonds to the next rows' (weights 1/2 - delta,
// 1 + delta); over this band the weights add to the 1.5 rows of the body, so under a uniform
// strain its DEM mean is the lattice's homogenised stress whatever delta is, where the one-cell
// edge window reads 1 - delta/2 of it (mesh 1: Windows.FibreBandReadsTheLatticeStress...).
dem::Window fibre_band(const dem::Model& m, int k);

// The DEM's answers of the windowed comparison [MPa]: the extremes over windows (consistent
// stress) and over particles (eq10_name, eq. (10)), and the window stress of `window_particles`
// (name -> particle whose window is asked, e.g. the midspan fibres).
void windowed_dem_metrics(const WindowedDem& w, std::map<std::string, double>& out,
                          const std::map<std::string, int>& window_particles);

// The FEM's answers to the same questions on one level: the same extremes (windows averaged,
// discs averaged), the FEM at the DEM extremes' places (fem_at_dem_<metric>), the window stress
// of window_particles, and the field errors against the DEM (cmp_field_l2_rel,
// cmp_field_max_rel on the windows, cmp_field_l2_rel_eq10 on the discs). Keeps the level's
// window and disc fields in `fields` (the last call is the finest level).
// The weighted L2 norm of an error field over that of `fem`, and its largest entry over the FEM's
// largest, over the entries with use[i] (weights: window areas; empty: 1 each); tau counts
// twice (the tensor's norm). NaN when the FEM field is zero there.
std::array<double, 2> relative_field_norms(const std::vector<std::array<double, 3>>& err,
                                           const std::vector<std::array<double, 3>>& fem,
                                           const std::vector<char>& use,
                                           const std::vector<double>& weight);

struct FemFields {
  std::vector<std::array<double, 3>> window, disc;
};
void windowed_fem_metrics(const WindowedDem& w, const dem::Model& m, const fem::Sampler& smp,
                          const std::map<std::string, int>& window_particles,
                          std::map<std::string, double>& out, FemFields& fields);

// The paired extremes of both methods with their places and each at the other's place.
// `fem_rel` is the relative tolerance of a tie (see same_place).
std::vector<PairedExtreme> paired_extremes(const WindowedDem& w, const dem::Model& m,
                                           const FemFields& fem, bool eq10, double fem_rel);

}  // namespace bbm::compare

// Packings and bond detection: counts by hand, edge tags, and the cell search against the
// O(N^2) definition.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "dem/packing.h"

using namespace bbm;
using namespace bbm::dem;

namespace {
Geometry rect(double w, double h) { return {w, h, 1.0}; }

std::set<std::pair<int, int>> brute_force(const Particles& p, double tol) {
  std::set<std::pair<int, int>> out;
  for (int a = 0; a < p.size(); ++a)
    for (int b = a + 1; b < p.size(); ++b)
      if (std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]) <= (1 + tol) * (p.r[a] + p.r[b]))
        out.insert({a, b});
  return out;
}
std::set<std::pair<int, int>> as_set(const BondList& b) {
  std::set<std::pair<int, int>> out;
  for (int k = 0; k < b.size(); ++k) out.insert({b.i[k], b.j[k]});
  return out;
}
}  // namespace

// Square grid on the outline: (W/s + 1)(H/s + 1) discs; bonds: horizontal (W/s)(H/s + 1) plus
// vertical (W/s + 1)(H/s). Column of PAPER_NOTES: 11 x 21 = 231 discs, 210 + 220 = 430 bonds.
TEST(Packing, SquareCountsAndEdges) {
  const Particles p = make_packing(Packing::square, rect(1.0, 2.0), 0.1);
  EXPECT_EQ(p.size(), 231);
  EXPECT_EQ(detect_bonds(p, 0.02).size(), 430);
  EXPECT_EQ(p.on(Edge::top).size(), 11u);
  EXPECT_EQ(p.on(Edge::left).size(), 21u);
  for (int k : p.on(Edge::top)) EXPECT_DOUBLE_EQ(p.y[k], 2.0);
  for (int k : p.on(Edge::right)) EXPECT_NEAR(p.x[k], 1.0, 1e-12);
  // Sorted along the edge.
  const auto& top = p.on(Edge::top);
  EXPECT_TRUE(std::is_sorted(top.begin(), top.end(),
                             [&](int a, int b) { return p.x[a] < p.x[b]; }));
}

// Square plus one 0.4 r disc per cell, bonded to the four corners across a gap of
// (sqrt(2) - 1.4) r ~ 1 % of r1 + r2: 231 + 10 * 20 = 431 discs, 430 + 4 * 200 = 1230 bonds.
// A tolerance below the 1 % gap (0.5 %) leaves the centre discs unbonded.
TEST(Packing, SquareCenteredCountsAndTolerance) {
  const Particles p = make_packing(Packing::square_centered, rect(1.0, 2.0), 0.1);
  EXPECT_EQ(p.size(), 431);
  EXPECT_EQ(detect_bonds(p, 0.02).size(), 1230);
  EXPECT_EQ(detect_bonds(p, 0.005).size(), 430);
  EXPECT_NEAR(p.r.back(), 0.4 * 0.05, 1e-15);
  EXPECT_EQ(p.on(Edge::bottom).size(), 11u);  // centre discs are not on the outline
}

// Hexagonal close packing: rows sqrt(3) r apart, floor(H / (sqrt(3) r)) + 1 = 24 rows for the
// column, 11 and 10 discs alternately: 12 * 11 + 12 * 10 = 252. Bonds: 10 per even row, 9 per
// odd row along x (12 * 19 = 228), and 20 between each pair of adjacent rows (23 * 20 = 460).
TEST(Packing, HexagonalCounts) {
  const Particles p = make_packing(Packing::hexagonal, rect(1.0, 2.0), 0.1);
  EXPECT_EQ(p.size(), 252);
  EXPECT_EQ(detect_bonds(p, 0.02).size(), 228 + 460);
  EXPECT_EQ(p.on(Edge::left).size(), 12u);  // even rows only: odd rows start at x = r
  EXPECT_EQ(p.on(Edge::top).size(), 10u);   // row 23 is odd
}

TEST(Packing, SpacingMustDivideTheBody) {
  EXPECT_THROW(make_packing(Packing::square, rect(1.0, 2.0), 0.3), InputError);
  EXPECT_THROW(make_packing(Packing::hexagonal, rect(1.05, 2.0), 0.1), InputError);
}

// The cell search finds exactly the pairs the O(N^2) definition does, on a jittered packing
// with mixed radii (cells of 2 r_max (1 + tol) hold every candidate neighbour).
TEST(Packing, CellSearchEqualsBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01), radius(0.02, 0.05);
  Particles p;
  for (int j = 0; j < 25; ++j)
    for (int i = 0; i < 30; ++i) p.add(0.08 * i + jitter(rng), 0.08 * j + jitter(rng), radius(rng));
  for (double tol : {0.0, 0.02, 0.1}) {
    const auto fast = as_set(detect_bonds(p, tol));
    EXPECT_EQ(fast, brute_force(p, tol)) << "tol " << tol;
    EXPECT_FALSE(fast.empty());
  }
}

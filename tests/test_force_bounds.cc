// The force and stress bars of dem/force_bounds.h, checked against the derivation's own worst
// case: for a linear functional phi(u) = g^T u the largest |phi(e)| over errors of energy norm
// E is sqrt(g^T K^-1 g) E, attained at e = K^-1 g. So with e = K^-1 g (a direct solve with g as
// the load) and E = sqrt(e^T K e) = sqrt(g^T e), every bar must be at least |phi(e)|; a bar with
// a coefficient too small, a term left out or a wrong lever arm fails there. Random errors check
// the max- and |.|-type quantities (sigma_max, tau, the broken count) the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "compare/bars.h"
#include "dem/force_bounds.h"
#include "dem/model.h"
#include "test_util.h"

using namespace bbm;
using namespace bbm::dem;

namespace {

// The DOFs a functional of the particles `around` can depend on: theirs and their bonded
// neighbours' (a particle's stress takes its bonds' forces, and so both ends' DOFs).
std::vector<int> dofs_near(const Model& m, const std::vector<int>& around) {
  std::vector<char> in(m.particles.size(), 0);
  for (int k : around) in[k] = 1;
  std::vector<char> take(in);
  for (int b = 0; b < m.bonds.size(); ++b)
    if (in[m.bonds.i[b]] || in[m.bonds.j[b]]) take[m.bonds.i[b]] = take[m.bonds.j[b]] = 1;
  std::vector<int> out;
  for (int k = 0; k < m.particles.size(); ++k)
    if (take[k])
      for (int d = 0; d < 3; ++d)
        if (!m.held[3 * k + d]) out.push_back(3 * k + d);
  return out;
}

using Functional = std::function<double(const Result&)>;

// phi's gradient g over `dofs` (phi is affine: the consistent stress adds the loads, a constant),
// the worst error e = K^-1 g and its energy norm: {phi(e) - phi(0), E}.
std::pair<double, double> worst_case(const Model& m, const Functional& phi,
                                     const std::vector<int>& dofs) {
  Model mg = m;
  mg.f_ext.setZero();
  Eigen::VectorXd unit = Eigen::VectorXd::Zero(m.dofs());
  const double phi0 = phi(post_process(m, unit));
  for (int d : dofs) {
    unit[d] = 1.0;
    mg.f_ext[d] = phi(post_process(m, unit)) - phi0;
    unit[d] = 0.0;
  }
  const Eigen::VectorXd e = solve_static(mg);
  return {phi(post_process(m, e)) - phi0, std::sqrt(mg.f_ext.dot(e))};
}

Model hexagonal_with_anchors() {
  Scene h = test::fixed_beam_scene(0.1);
  h.dem.packing = Packing::hexagonal;
  h.dem.wall_anchors = true;
  h.dem.lambdas = {0.8};
  return build_model(h, 0.8);
}

// One bond in the middle, one at the clamp (its end held), and the particles: one inside, one
// held at the clamp (its reactions enter the consistent stress), one with an anchor if any.
void check_worst_cases(const Model& m, const char* what) {
  const Particles& p = m.particles;
  int inner = 0, held = -1, anchored = m.anchors.empty() ? -1 : m.anchors.front().particle;
  double best = INFINITY;
  for (int k = 0; k < p.size(); ++k) {
    const double d = std::hypot(p.x[k] - 0.5 * m.body.width, p.y[k] - 0.5 * m.body.height);
    if (d < best) best = d, inner = k;
    if (held < 0 && m.held[3 * k] && m.held[3 * k + 1] && p.y[k] > 0.4 * m.body.height) held = k;
  }
  ASSERT_GE(held, 0) << what;
  int bond_in = -1, bond_clamp = -1;  // the clamp's: from a held particle to a free one
  for (int b = 0; b < m.bonds.size(); ++b) {
    if (bond_in < 0 && (m.bonds.i[b] == inner || m.bonds.j[b] == inner)) bond_in = b;
    const int other = m.bonds.i[b] == held ? m.bonds.j[b] : m.bonds.i[b];
    if (bond_clamp < 0 && (m.bonds.i[b] == held || m.bonds.j[b] == held) && !m.held[3 * other])
      bond_clamp = b;
  }
  const Result zero = post_process(m, Eigen::VectorXd::Zero(m.dofs()));
  auto expect = [&](const char* name, const Functional& phi, const std::vector<int>& around,
                    const std::function<double(const ForceBars&)>& bar) {
    const auto [value, E] = worst_case(m, phi, dofs_near(m, around));
    ASSERT_GT(E, 0) << what << " " << name;
    const double b = bar(force_bars(m, zero, E));
    EXPECT_LE(std::abs(value), b * (1 + 1e-9)) << what << ": " << name;
    EXPECT_GT(std::abs(value), 0.0) << what << ": " << name << " (a functional of nothing)";
  };
  ASSERT_GE(bond_clamp, 0) << what;
  for (int b : {bond_in, bond_clamp}) {
    const int i = m.bonds.i[b], j = m.bonds.j[b];
    expect("N", [b](const Result& r) { return r.bonds.N[b]; }, {i, j},
           [b](const ForceBars& f) { return f.bonds.N[b]; });
    expect("V", [b](const Result& r) { return r.bonds.V[b]; }, {i, j},
           [b](const ForceBars& f) { return f.bonds.V[b]; });
    expect("Mi", [b](const Result& r) { return r.bonds.Mi[b]; }, {i, j},
           [b](const ForceBars& f) { return f.bonds.Mi[b]; });
    expect("Mj", [b](const Result& r) { return r.bonds.Mj[b]; }, {i, j},
           [b](const ForceBars& f) { return f.bonds.Mj[b]; });
    const double w = m.bonds.h[b] / (2 * m.bonds.I[b]);  // N/A + Mi h/(2I), linear
    expect("N/A + Mi h/2I", [b, w, &m](const Result& r) { return r.bonds.N[b] / m.bonds.A[b] + r.bonds.Mi[b] * w; },
           {i, j}, [b](const ForceBars& f) { return f.bonds.sigma_max[b]; });
  }
  std::vector<int> particles{inner, held};
  if (anchored >= 0) particles.push_back(anchored);
  for (int k : particles) {
    using PS = ParticleStress;
    const std::pair<const char*, std::vector<double> PS::*> comps[] = {
        {"xx", &PS::xx}, {"xy", &PS::xy}, {"yx", &PS::yx}, {"yy", &PS::yy}};
    for (const auto& [c, field] : comps) {
      const auto f = field;
      expect((std::string("eq10 ") + c).c_str(), [k, f](const Result& r) { return (r.stress.*f)[k]; },
             {k}, [k, f](const ForceBars& b) { return (b.stress.*f)[k]; });
      expect((std::string("consistent ") + c).c_str(),
             [k, f](const Result& r) { return (r.consistent.*f)[k]; }, {k},
             [k, f](const ForceBars& b) { return (b.consistent.*f)[k]; });
    }
  }
  // A section at midspan: N, V, M of every bond crossing it.
  const double x0 = 0.5 * m.body.width + 1e-6, yc = 0.5 * m.body.height;
  std::vector<int> cut;
  for (int b = 0; b < m.bonds.size(); ++b)
    if ((p.x[m.bonds.i[b]] < x0) != (p.x[m.bonds.j[b]] < x0))
      cut.insert(cut.end(), {m.bonds.i[b], m.bonds.j[b]});
  ASSERT_FALSE(cut.empty());
  const auto sec = [&](const Result& r) { return compare::dem_section(m, r, x0, yc); };
  expect("section N", [&](const Result& r) { return sec(r).N; }, cut,
         [&](const ForceBars& f) { return section_bars(m, f, x0, yc).N; });
  expect("section V", [&](const Result& r) { return sec(r).V; }, cut,
         [&](const ForceBars& f) { return section_bars(m, f, x0, yc).V; });
  expect("section M", [&](const Result& r) { return sec(r).M; }, cut,
         [&](const ForceBars& f) { return section_bars(m, f, x0, yc).M; });
}

}  // namespace

// Where the bars are exact: one bond clamped at one end, so K is that end's block k_jj and the
// worst case of a force on the free end, a row of k_jj, is sqrt((k_jj)_cc) E itself. N, V and M_j
// and the eq. (10) stress of the free particle (its bond's force times the contact's arm) reach
// their bars to round-off: a coefficient too large fails here as one too small fails below.
TEST(ForceBounds, BarsAreAttainedOnASingleBond) {
  const Model m = test::chain(1, 0.6, 0.1, 0.7);  // one bond at an angle, clamped at particle 0
  const Result zero = post_process(m, Eigen::VectorXd::Zero(m.dofs()));
  const std::vector<int> free{3, 4, 5};
  const std::pair<Functional, std::function<double(const ForceBars&)>> cases[] = {
      {[](const Result& r) { return r.bonds.N[0]; }, [](const ForceBars& f) { return f.bonds.N[0]; }},
      {[](const Result& r) { return r.bonds.V[0]; }, [](const ForceBars& f) { return f.bonds.V[0]; }},
      {[](const Result& r) { return r.bonds.Mj[0]; }, [](const ForceBars& f) { return f.bonds.Mj[0]; }},
      {[](const Result& r) { return r.stress.xx[1]; }, [](const ForceBars& f) { return f.stress.xx[1]; }},
      {[](const Result& r) { return r.stress.yx[1]; }, [](const ForceBars& f) { return f.stress.yx[1]; }},
      {[](const Result& r) { return r.stress.yy[1]; }, [](const ForceBars& f) { return f.stress.yy[1]; }}};
  int n = 0;
  for (const auto& [phi, bar] : cases) {
    const auto [value, E] = worst_case(m, phi, free);
    EXPECT_NEAR(std::abs(value) / bar(force_bars(m, zero, E)), 1.0, 1e-9) << "case " << n++;
  }
}

// The consistent stress of a held particle takes its reactions at the support point, so its
// bar's coefficient is the contact's arm minus the support point's (force_bounds.cc). One bond in
// a rectangle, its left particle clamped on the left edge: the force on the clamped end is a
// function of the free end's DOFs whose worst case reaches its bar (k_00 = k_01 k_11^-1 k_10, the
// clamped bond being statically determinate), so xx and xy of the clamped particle's consistent
// stress attain their bars too.
TEST(ForceBounds, BarsAreAttainedAtAClampedParticle) {
  Scene s;
  s.file = "one bond in a box";
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.geometry.width = 0.2;
  s.geometry.height = 0.1;
  s.geometry.thickness = 0.8;
  Particles p;
  p.add(0.05, 0.05, 0.05);
  p.add(0.15, 0.05, 0.05);
  BondList bl;
  bl.i.push_back(0);
  bl.j.push_back(1);
  p.edge[static_cast<int>(Edge::left)] = {0};
  s.supports[static_cast<int>(Edge::left)] = SupportKind::fixed;
  const Model m = build_model(std::move(p), bl, s, 0.7);
  ASSERT_EQ(m.tiles.area.size(), 2u);
  const Result zero = post_process(m, Eigen::VectorXd::Zero(m.dofs()));
  const std::vector<int> free{3, 4, 5};
  const std::pair<Functional, std::function<double(const ForceBars&)>> cases[] = {
      {[](const Result& r) { return r.consistent.xx[0]; },
       [](const ForceBars& f) { return f.consistent.xx[0]; }},
      {[](const Result& r) { return r.consistent.xy[0]; },
       [](const ForceBars& f) { return f.consistent.xy[0]; }}};
  int n = 0;
  for (const auto& [phi, bar] : cases) {
    const auto [value, E] = worst_case(m, phi, free);
    EXPECT_NEAR(std::abs(value) / bar(force_bars(m, zero, E)), 1.0, 1e-9) << "case " << n++;
  }
}

TEST(ForceBounds, EveryBarHoldsAtItsWorstCaseError) {
  check_worst_cases(build_model(test::fixed_beam_scene(0.1), 0.715), "square_centered");
  check_worst_cases(hexagonal_with_anchors(), "hexagonal with wall anchors");
}

// Random errors of every shape (held DOFs 0): each bond quantity, including the nonlinear
// sigma_max = N/A + max(|Mi|, |Mj|) h/(2I) and tau = 3|V|/(2A), and every particle stress
// component, changes by no more than its bar at E = ||e||_K.
TEST(ForceBounds, RandomErrorsStayWithinTheBars) {
  for (const Model& m : {build_model(test::fixed_beam_scene(0.1), 0.715), hexagonal_with_anchors()}) {
    const Eigen::VectorXd u = solve_static(m);
    const Result r = post_process(m, u);
    const Eigen::SparseMatrix<double> K = assemble_stiffness(m);
    std::mt19937 rng(7);
    std::normal_distribution<double> n01;
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd e(m.dofs());
      for (int d = 0; d < m.dofs(); ++d) e[d] = m.held[d] ? 0.0 : 1e-3 * u.cwiseAbs().maxCoeff() * n01(rng);
      const double E = std::sqrt(e.dot(K * e));
      const Result q = post_process(m, u + e);
      const ForceBars f = force_bars(m, r, E);
      double worst = 0;  // the largest |change| / bar: at most 1
      for (int b = 0; b < m.bonds.size(); ++b)
        for (const auto& [x, y, bar] :
             {std::tuple{q.bonds.N[b], r.bonds.N[b], f.bonds.N[b]},
              std::tuple{q.bonds.V[b], r.bonds.V[b], f.bonds.V[b]},
              std::tuple{q.bonds.Mi[b], r.bonds.Mi[b], f.bonds.Mi[b]},
              std::tuple{q.bonds.Mj[b], r.bonds.Mj[b], f.bonds.Mj[b]},
              std::tuple{q.bonds.sigma_max[b], r.bonds.sigma_max[b], f.bonds.sigma_max[b]},
              std::tuple{q.bonds.sigma_min[b], r.bonds.sigma_min[b], f.bonds.sigma_min[b]},
              std::tuple{q.bonds.tau[b], r.bonds.tau[b], f.bonds.tau[b]}})
          worst = std::max(worst, std::abs(x - y) / bar);
      for (int k = 0; k < m.particles.size(); ++k)
        for (const auto& [x, y, bar] :
             {std::tuple{q.stress.xx[k], r.stress.xx[k], f.stress.xx[k]},
              std::tuple{q.stress.yy[k], r.stress.yy[k], f.stress.yy[k]},
              std::tuple{q.stress.xy[k], r.stress.xy[k], f.stress.xy[k]},
              std::tuple{q.consistent.xx[k], r.consistent.xx[k], f.consistent.xx[k]},
              std::tuple{q.consistent.yy[k], r.consistent.yy[k], f.consistent.yy[k]},
              std::tuple{q.consistent.yx[k], r.consistent.yx[k], f.consistent.yx[k]}})
          worst = std::max(worst, std::abs(x - y) / bar);
      EXPECT_LE(worst, 1.0);
      EXPECT_GT(worst, 1e-4) << "the bars are vacuous for this error";
    }
  }
}

// The broken count: exact (no bond within its bar of a strength) far from every strength, and
// uncertain by the bonds at a strength when one is set exactly at a bond's stress.
TEST(ForceBounds, BrokenCountIsUncertainOnlyAtAStrength) {
  Model m = build_model(test::fixed_beam_scene(0.1), 0.715);
  const Result r = post_process(m, solve_static(m));
  EXPECT_EQ(force_bars(m, r, 1e-12).uncertain_breaks, 0);  // no strengths in the scene
  m.material.tensile_strength = r.bonds.sigma_max[0];
  EXPECT_GE(force_bars(m, r, 1e-12).uncertain_breaks, 1);
  m.ties.push_back({0, 1, 1.0});
  EXPECT_THROW(force_bars(m, r, 1e-12), MechanismError);
}

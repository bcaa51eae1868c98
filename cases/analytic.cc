#include "cases/analytic.h"

#include <array>
#include <cmath>

#include "cases/beam_statics.h"

namespace bbm {

namespace {
constexpr double kKappa = 5.0 / 6.0;  // shear correction of a rectangular section
}

bool analytic_section(const Scene& s, double x, double& v_kn, double& m_knm) {
  if (s.analytic == AnalyticKind::simply_supported) {  // statics of two bearings (issue 12)
    simple_beam_section(s, x, v_kn, m_knm);
    return true;
  }
  const double L = s.geometry.width;
  if (s.analytic == AnalyticKind::fixed_beam_uniform) {
    const double q = std::abs(s.load(Edge::top).line_load.y);
    v_kn = std::abs(q * (0.5 * L - x)) * 1e-3;
    m_knm = std::abs(q * (6 * L * x - 6 * x * x - L * L) / 12.0) * 1e-3;
    return true;
  }
  if (s.analytic == AnalyticKind::cantilever_end_load) {
    const double P = std::abs(s.load(Edge::right).line_load.y * s.geometry.height);
    v_kn = P * 1e-3;
    m_knm = P * (L - x) * 1e-3;
    return true;
  }
  return false;
}

double plane_modulus(const Scene& s) {
  const double E = s.material.young, nu = s.material.poisson;
  return s.fem.plane_strain ? E / (1.0 - nu * nu) : E;
}

std::string analytic_assumptions(const Scene& s) {
  const std::string plane =
      s.fem.plane_strain ? "plane strain (E' = E / (1 - nu^2), G = E / (2 (1 + nu)))"
                         : "plane stress (E' = E, G = E / (2 (1 + nu)))";
  switch (s.analytic) {
    case AnalyticKind::none: return "";
    case AnalyticKind::axial:
      return "uniaxial bar d = F l / (E' A) (eq. 11), " + plane +
             "; the held bottom edge restrains the lateral contraction there, which the bar "
             "ignores";
    case AnalyticKind::fixed_beam_uniform:
    case AnalyticKind::cantilever_end_load:
      return "Euler-Bernoulli bending plus Timoshenko shear, kappa = 5/6, " + plane +
             "; a clamped end of the plane model also holds the section's warping, which "
             "the beam leaves free (the plane model is slightly stiffer)";
  }
  return "";
}

namespace {

// What a closed form assumes of the scene: the supports (kind per edge, none elsewhere, no
// bearings) and the load (on one edge only, vertical). Empty when the scene meets it; else each
// assumption it contradicts, with the first key that does.
std::string contradiction(const Scene& s, const char* form, const std::array<SupportKind, 4>& sup,
                          Edge loaded, const char* supports_text, const char* load_text) {
  std::string supports, load;
  for (Edge e : kAllEdges)
    if (supports.empty() && s.support(e) != sup[static_cast<int>(e)])
      supports = std::string("supports.") + edge_name(e) +
                 (s.support(e) == SupportKind::none ? " is free" : " is set");
  if (supports.empty() && !s.bearings.empty()) supports = "supports.bearing is set";
  for (Edge e : kAllEdges)
    if (load.empty() && e != loaded && s.load(e).present)
      load = std::string("loads.") + edge_name(e) + " is set";
  if (load.empty() && !s.load(loaded).present)
    load = std::string("loads.") + edge_name(loaded) + " is missing";
  if (load.empty() && !s.patches.empty()) load = "loads.patch is set";
  if (load.empty() && s.load(loaded).line_load.x != 0.0)
    load = std::string("loads.") + edge_name(loaded) + " has a horizontal component";
  std::string out;
  if (!supports.empty()) out = std::string("supports: ") + supports_text + " (" + supports + ")";
  if (!load.empty())
    out += (out.empty() ? "" : "; ") + std::string("load kind: ") + load_text + " (" + load + ")";
  return out.empty() ? out : std::string(form) + " assumes " + out;
}

}  // namespace

std::string analytic_contradiction(const Scene& s) {
  using K = SupportKind;
  // Indexed by Edge: left, right, bottom, top.
  switch (s.analytic) {
    case AnalyticKind::none: return "";
    case AnalyticKind::axial:
      return contradiction(s, "axial", {K::none, K::none, K::fixed, K::none}, Edge::top,
                           "the bottom edge fixed and no other support",
                           "a vertical load on the top edge only");
    case AnalyticKind::fixed_beam_uniform:
      return contradiction(s, "fixed_beam_uniform", {K::fixed, K::fixed, K::none, K::none},
                           Edge::top, "both ends (left and right edges) fixed and no other support",
                           "a uniform vertical load on the top edge only");
    case AnalyticKind::cantilever_end_load:
      return contradiction(s, "cantilever_end_load", {K::fixed, K::none, K::none, K::none},
                           Edge::right, "the left edge fixed and no other support",
                           "a vertical load on the right (free) end only");
    case AnalyticKind::simply_supported:
      if (const std::string why = simple_beam_unsupported(s); !why.empty())
        return "simply_supported: " + why;
      return "";
  }
  return "";
}

double axial_reference_displacement(const Scene& s) {
  if (s.analytic != AnalyticKind::axial)
    throw InputError(s.file, "analytic", "this needs an axial column (analytic = \"axial\")");
  const double F = std::abs(s.total_load().y);
  const double A = s.geometry.width * s.geometry.thickness;
  // The paper's d_a (eq. 11) with E: the DEM's beams know no plane (the calibration of
  // Tables 1-2 is against this), unlike the closed form of analytic_metrics.
  return F * s.geometry.height / (s.material.young * A);
}

std::map<std::string, double> analytic_metrics(const Scene& s) {
  std::map<std::string, double> out;
  const Geometry& g = s.geometry;
  const double E = plane_modulus(s), nu = s.material.poisson;
  const double G = s.material.young / (2.0 * (1.0 + nu));
  const double A = g.height * g.thickness;                      // beam section (depth x b)
  const double I = g.thickness * g.height * g.height * g.height / 12.0;
  switch (s.analytic) {
    case AnalyticKind::none: break;
    case AnalyticKind::simply_supported: out = simple_beam_metrics(s); break;  // beam_statics.h
    case AnalyticKind::axial: {
      const double Fy = s.total_load().y;  // signed
      const double Acol = g.width * g.thickness;
      out["uy_top_mean_mm"] = Fy * g.height / (E * Acol) * 1e3;
      out["sy_mpa"] = Fy / Acol * 1e-6;
      break;
    }
    case AnalyticKind::fixed_beam_uniform: {
      const double q = s.load(Edge::top).line_load.y;  // signed, N/m
      const double L = g.width;
      const double eb = q * std::pow(L, 4) / (384.0 * E * I);
      const double sh = q * L * L / (8.0 * kKappa * G * A);
      out["uy_mid_eb_mm"] = eb * 1e3;
      out["uy_mid_mm"] = (eb + sh) * 1e3;
      out["m_end_knm"] = std::abs(q) * L * L / 12.0 * 1e-3;
      out["m_mid_knm"] = std::abs(q) * L * L / 24.0 * 1e-3;
      out["v_quarter_kn"] = std::abs(q) * L / 4.0 * 1e-3;
      out["sx_mid_bottom_mpa"] = std::abs(q) * L * L / 24.0 * (0.5 * g.height) / I * 1e-6;
      break;
    }
    case AnalyticKind::cantilever_end_load: {
      const double P = s.load(Edge::right).line_load.y * g.height;  // signed total force
      const double L = g.width;
      out["uy_tip_eb_mm"] = P * L * L * L / (3.0 * E * I) * 1e3;
      out["uy_tip_mm"] = (P * L * L * L / (3.0 * E * I) + P * L / (kKappa * G * A)) * 1e3;
      break;
    }
  }
  return out;
}

}  // namespace bbm

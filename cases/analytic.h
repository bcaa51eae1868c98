// Closed-form answers for the scenes that have one (scene key `analytic`), in the units of the
// metric names (mm, MPa). Derived by hand; cited in cases/README.md.
#pragma once

#include <map>
#include <string>

#include "cases/scene.h"

namespace bbm {

// Metric name -> closed-form value. Empty for AnalyticKind::none. E' is the modulus of the
// plane: E in plane stress (sigma_zz = 0); in plane strain eps_zz = 0 gives
// sigma_zz = nu sigma_xx, so a fibre free across the depth (sigma_yy = 0) has
// eps_xx = (1 - nu^2) sigma_xx / E: E' = E / (1 - nu^2). Shear is the same in both planes,
// G = E / (2 (1 + nu)).
//  axial (bar, load on top, bottom held):  uy_top_mean_mm = -F l / (E' A)  (eq. 11 with E'),
//     sy_mpa = -F/A
//  fixed_beam_uniform (clamped both ends, q on top):
//     uy_mid_eb_mm = -q L^4 / (384 E' I)                 (Euler-Bernoulli)
//     uy_mid_mm    = -(q L^4 / (384 E' I) + q L^2 / (8 kappa G A))   (Timoshenko, kappa = 5/6)
//     m_end_knm = q L^2 / 12, m_mid_knm = q L^2 / 24, v_quarter_kn = q L / 4
//     sx_mid_bottom_mpa = M_mid (h/2) / I  (beam theory fibre stress at midspan)
//  simply_supported (two bearings on the bottom edge, vertical loads): cases/beam_statics.h
//  cantilever_end_load (left clamped, total force P on the right edge):
//     uy_tip_mm = -(P L^3 / (3 E' I) + P L / (kappa G A))
std::map<std::string, double> analytic_metrics(const Scene& s);

// The assumptions the scene's closed forms rest on, in one line for reports (empty for none):
// the beam or bar theory, kappa, the plane and the modulus it implies, and what the plane
// model does differently (the clamped face).
std::string analytic_assumptions(const Scene& s);

// E' of the scene's plane: E (plane stress) or E / (1 - nu^2) (plane strain).
double plane_modulus(const Scene& s);

// Beam-theory section resultants at x (|V| [kN], |M| [kN m]) for the scenes with a closed form
// of them: fixed_beam_uniform (V = q (L/2 - x), M = q (6 L x - 6 x^2 - L^2) / 12, the
// Euler-Bernoulli end moment q L^2 / 12) and cantilever_end_load (V = P, M = P (L - x)).
// False when the scene has none.
bool analytic_section(const Scene& s, double x, double& v_kn, double& m_knm);

// Why the scene contradicts its `analytic` form's assumptions, naming the assumption (supports,
// load kind): e.g. a cantilever form on a beam clamped at both ends, a uniform-load form on an
// end load. Empty when it does not (or for none). The plane is no assumption: every form uses
// the plane's modulus E' (plane_modulus). scene_validate.cc refuses a contradiction as bad input.
std::string analytic_contradiction(const Scene& s);

// The axial column's d_a = F l / (E A) [m] (eq. 11, with E whatever fem.plane says: the
// calibration's reference), F from the loads, l = height, A = width * thickness. Throws InputError if the scene is not `analytic = "axial"`.
double axial_reference_displacement(const Scene& s);

}  // namespace bbm

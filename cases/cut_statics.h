// The statics of a section cut: N, V [N] and M [N m] that the part of the body right of x = x_c
// exerts on the part left of it, about (x_c, y_c), counter-clockwise (sagging) positive (the
// convention of dem/section.h and the FEM's cut), where the scene's statics fixes them:
//  - every support on one side of the cut (a cantilever at any cut, a beam's overhang): the
//    other side is a free body loaded by the scene's loads alone, whatever the supports;
//  - a beam on two bearings with vertical loads (cases/beam_statics.h): the reactions by the
//    two equilibrium equations, acting at the bearings' centres (a rotating plate's reaction
//    passes through its centre; a fixed plate is not a simple support and is not taken).
// Elsewhere the cut's resultant depends on the body's stiffness: none.
#pragma once

#include <optional>
#include <string>

#include "cases/scene.h"

namespace bbm {

struct CutStatics {
  double N = 0.0, V = 0.0, M = 0.0;
  std::string why;  // which free body gave it, for reports
};

std::optional<CutStatics> cut_statics(const Scene& s, double x, double yc);

// The sum of the magnitudes of the scene's loads [N]: the force scale of its resultants.
double load_scale(const Scene& s);

}  // namespace bbm

// Helpers shared by the tests and benchmarks: scenes built in code, fresh folders.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "cases/scene.h"
#include "dem/model.h"

namespace bbm::test {

// A straight chain of n bonds along direction phi, clamped at particle 0, as a DEM model (discs
// of radius spacing / 2, E = 30 GPa, nu = 0.25, b = 0.8 m), the tip loaded by tip_force.
inline dem::Model chain(int n, double phi, double spacing, double lambda, Vec2 tip_force = {}) {
  Scene s;
  s.file = "chain";
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.geometry.thickness = 0.8;
  dem::Particles p;
  for (int k = 0; k <= n; ++k)
    p.add(k * spacing * std::cos(phi), k * spacing * std::sin(phi), 0.5 * spacing);
  dem::BondList bl;
  for (int k = 0; k < n; ++k) {
    bl.i.push_back(k);
    bl.j.push_back(k + 1);
  }
  // Supports and loads by hand (a chain is no rectangle): clamp particle 0, load the tip.
  p.edge[static_cast<int>(Edge::left)] = {0};
  s.supports[static_cast<int>(Edge::left)] = SupportKind::fixed;
  dem::Model m = dem::build_model(std::move(p), bl, s, lambda);
  m.f_ext[3 * n] = tip_force.x;
  m.f_ext[3 * n + 1] = tip_force.y;
  return m;
}

// The paper's fixed beam (section 4) without a file: 6 m x 1 m x 1 m, clamped ends, 250 kN/m.
inline Scene fixed_beam_scene(double spacing = 0.1) {
  Scene s;
  s.file = "fixed_beam";
  s.name = "fixed_beam";
  s.geometry = {6.0, 1.0, 1.0};
  s.material.young = 30e9;
  s.material.poisson = 0.25;
  s.supports[static_cast<int>(Edge::left)] = SupportKind::fixed;
  s.supports[static_cast<int>(Edge::right)] = SupportKind::fixed;
  s.loads[static_cast<int>(Edge::top)] = {true, {0.0, -250e3}, false};
  s.dem.packing = Packing::square_centered;
  s.dem.spacing = spacing;
  s.dem.lambdas = {0.715};
  s.analytic = AnalyticKind::fixed_beam_uniform;
  return s;
}

// The smallest valid scene file: a 1 x 2 m square-packed column under a top load. Tests append
// keys to its last table ([dem]) or edit it.
inline const std::string kSmallColumnToml = R"(
name = "t"
[geometry]
width = 1.0
height = 2.0
thickness = 1.0
[material]
young = 30e9
poisson = 0.25
[supports]
bottom = "fixed"
[loads.top]
total_force = [0.0, -15e6]
[dem]
packing = "square"
spacing = 0.1
lambda = 0.7
)";

// An empty folder under the temporary directory, unique to this process.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A whole file's bytes (empty if it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace bbm::test

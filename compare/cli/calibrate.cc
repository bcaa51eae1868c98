// bbm calibrate: the paper's lambda fit on the axial column (Tables 1 and 2), or with --lattice
// every calibration policy's parameters at the scene's packing and spacing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cases/analytic.h"
#include "compare/cli/commands.h"
#include "compare/cli/shared.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "dem/blocks.h"
#include "dem/calibrate.h"
#include "dem/homogenise.h"
#include "dem/policy.h"

namespace bbm::compare {

using namespace cli;

namespace {

// bbm calibrate --lattice: every policy's parameters for the scene's packing and spacing, the
// homogenised lattice's E_x, nu_xy, G beside the same measured on a block of 40 x 40 spacings.
int calibrate_lattice(const Scene& loaded, const CalibrateOptions& o, std::ostream& out) {
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream txt;
  const double E = loaded.material.young;
  txt << loaded.name << ": " << packing_name(loaded.dem.packing) << ", spacing "
      << loaded.dem.spacing << " m, E = " << E * 1e-9 << " GPa, nu = " << loaded.material.poisson
      << "\n"
      << "  policy   lambda  E_bond/E | lattice (closed form): E_x/E   nu_xy    G/E | block "
         "40 x 40: E_x/E   nu_xy    G/E | parameters\n";
  for (CalibrationPolicy pol : {CalibrationPolicy::paper, CalibrationPolicy::column, CalibrationPolicy::lattice,
                          CalibrationPolicy::section}) {
    Scene s = loaded;
    s.dem.calibration = pol;
    s.dem.resolved = false;
    s.dem.edge_delta = {NAN, NAN};
    s.dem.clamp_holds_rotation = true;
    s.dem.wall_anchors = false;
    if (pol != CalibrationPolicy::paper) s.dem.bond_young.reset();
    if (pol == CalibrationPolicy::paper && (loaded.dem.calibration != CalibrationPolicy::paper))
      s.dem.lambdas = {dem::table2_lambda(s.dem.packing)};
    dem::resolve_calibration(s, calibration_cache_dir());
    const double lam = s.dem.lambda(), Eb = s.dem.bond_young.value_or(E);
    const dem::LatticeConstants c = dem::scene_lattice(s, lam, Eb);
    const dem::BlockTest b = dem::block_test(s, 40);
    txt << "  " << std::left << std::setw(8) << calibration_name(pol) << std::right << " "
        << fixed(lam, 4) << " " << std::setw(9) << fixed(Eb / E, 4) << " | " << std::setw(28)
        << fixed(c.Ex() / E, 4) << " " << std::setw(7) << fixed(c.nu_xy(), 4) << " "
        << std::setw(6) << fixed(c.G() / E, 4) << " | " << std::setw(19)
        << fixed(b.measured.Ex() / E, 4) << " " << std::setw(7) << fixed(b.measured.nu_xy(), 4)
        << " " << std::setw(6) << fixed(b.measured.G() / E, 4) << " | " << s.dem.calibration_note
        << "\n";
    rows.push_back({{"policy", calibration_name(pol)},
                    {"lambda", lam},
                    {"bond_young", Eb},
                    {"edge_delta", {finite_or_null(s.dem.edge_delta[0]),
                                    finite_or_null(s.dem.edge_delta[1])}},
                    {"lattice", {{"Ex", c.Ex()}, {"Ey", c.Ey()}, {"nu_xy", c.nu_xy()},
                                 {"G", c.G()}}},
                    {"block", {{"cells", b.cells}, {"particles", b.particles},
                               {"Ex", b.measured.Ex()}, {"Ey", b.measured.Ey()},
                               {"nu_xy", b.measured.nu_xy()}, {"G", b.measured.G()}}},
                    {"note", s.dem.calibration_note}});
  }
  txt << "  (block: the central 4 x 4 cells of a 40 x 40-spacing block under compression "
         "along x, along y and shear; it differs from the closed form by O(1/n^2), about "
         "5e-4 at n = 40: dem/README.md, \"Homogenisation\")\n";
  if (!o.quiet) out << txt.str();
  if (!o.json.empty())
    write_file_atomic(o.json, nlohmann::json{{"case", loaded.name},
                                             {"packing", packing_name(loaded.dem.packing)},
                                             {"spacing", loaded.dem.spacing},
                                             {"policies", rows}}
                                  .dump(2) + "\n");
  return 0;
}

}  // namespace

int cmd_calibrate(const CalibrateOptions& o, std::ostream& out) {
  const Scene s = load_scene(o.scene, o.sets);
  if (o.lattice) {
    if (!o.json.empty()) ensure_writable_file("--json", o.json);
    return calibrate_lattice(s, o, out);
  }
  std::vector<double> lambdas = o.lambdas;
  if (lambdas.empty()) lambdas = s.dem.lambdas;
  if (lambdas.size() < 2 && s.paper) lambdas = s.paper->lambdas;
  if (lambdas.size() < 2)
    throw InputError(s.file, "dem.lambda", "calibrate needs two or more lambdas (or --lambdas)");
  axial_reference_displacement(s);  // the scene must be an axial column
  if (!o.json.empty()) ensure_writable_file("--json", o.json);
  const dem::Calibration c = dem::calibrate(s, lambdas);
  if (!o.quiet) {
    out << s.name << " (" << packing_name(s.dem.packing) << ", spacing " << s.dem.spacing
        << " m, " << c.particles << " particles, d_a = " << fixed(c.d_a_mm, 4) << " mm)\n"
        << calibration_table_text(s, c);
  }
  const CalibrationCheck chk = check_calibration(s, c);
  if (!o.json.empty()) write_file_atomic(o.json, calibration_json(s, c).dump(2) + "\n");
  return chk.pass ? 0 : 1;
}

}  // namespace bbm::compare

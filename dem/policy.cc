#include "dem/policy.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "cases/files.h"
#include "dem/homogenise.h"
#include "dem/packing.h"

namespace bbm::dem {

namespace fs = std::filesystem;

namespace {

std::string num(double v, int digits = 4) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

// Table 1's lambdas (the paper's section 3).
const std::vector<double>& table1_lambdas() {
  static const std::vector<double> l{1.0, 0.85, 0.70, 0.50};
  return l;
}

std::string cache_name(const Scene& s) {
  std::ostringstream n;
  n.precision(17);
  n << "column_" << packing_name(s.dem.packing) << "_a" << s.dem.spacing << "_t"
    << s.dem.bond_tolerance;
  if (s.dem.packing == Packing::square_centered) n << "_s" << s.dem.small_radius;
  return n.str() + ".txt";
}

}  // namespace

Scene calibration_column(const Scene& s) {
  Scene c;
  c.file = s.file;
  c.name = s.name + "_calibration_column";
  const double a = s.dem.spacing, w = a * std::max(1.0, std::round(1.0 / a));
  c.geometry = {w, 2.0 * w, 1.0};
  c.material.young = s.material.young;
  c.material.poisson = s.material.poisson;
  c.supports[static_cast<int>(Edge::bottom)] = SupportKind::fixed;
  EdgeLoad top;
  top.present = true;
  top.line_load = {0.0, -15e6};  // the paper's 15 MN over 1 m; d/d_a does not depend on it
  c.loads[static_cast<int>(Edge::top)] = top;
  c.analytic = AnalyticKind::axial;
  c.dem.packing = s.dem.packing;
  c.dem.spacing = a;
  c.dem.small_radius = s.dem.small_radius;
  c.dem.bond_tolerance = s.dem.bond_tolerance;
  c.dem.lambdas = table1_lambdas();
  c.dem.resolved = true;
  return c;
}

namespace {

// Cache entry, format 03: "BBMCAL03 <CRC-32 of the rest>\n<key>\n<values>\n". The key is the
// column's packing, spacing and bond rules and the code version (cases/files.h).
constexpr char kCalMagic[] = "BBMCAL03";

std::string entry_key(const Scene& s) { return cache_name(s) + ";" + code_version(); }

std::string values_line(const ColumnCalibration& c) {
  std::ostringstream v;
  v.precision(17);
  v << c.lambda_fit << " " << c.lambda_root << " " << c.a << " " << c.b << " " << c.r2 << " "
    << c.particles;
  return v.str();
}

// The entry's values, or the reason it is not one ("" with nothing: not this key's entry).
std::string read_entry(const std::string& bytes, const std::string& key, ColumnCalibration& out,
                       bool& ours) {
  ours = false;
  std::istringstream in(bytes);
  std::string magic, k, values;
  uint32_t crc = 0;
  if (!(in >> magic >> crc) || magic != kCalMagic) return "not of format 03";
  in.get();
  const std::string rest = bytes.substr(static_cast<size_t>(in.tellg()));
  if (crc32_of(rest) != crc) return "its CRC-32 does not match its bytes";
  std::istringstream r(rest);
  if (!std::getline(r, k) || !std::getline(r, values)) return "it is cut short";
  if (k != key) return "";  // another column (a hash collision cannot happen: the name is the key)
  ours = true;
  std::istringstream v(values);
  if (!(v >> out.lambda_fit >> out.lambda_root >> out.a >> out.b >> out.r2 >> out.particles))
    return "its values do not parse";
  // What a calibration produces: lambda* in (0, 2], a fit whose lambda* is a^(-1/b) (eq. (12)
  // solved for d/d_a = 1), r2 in [0, 1], particles > 0.
  const double from_fit = std::pow(out.a, -1.0 / out.b);
  if (!(out.lambda_fit > 0 && out.lambda_fit <= 2 && out.lambda_root > 0 &&
        out.lambda_root <= 2 && out.a > 0 && std::isfinite(out.b) && out.b != 0 &&
        std::abs(from_fit - out.lambda_fit) <= 1e-9 * out.lambda_fit && out.r2 >= 0 &&
        out.r2 <= 1 && out.particles > 0))
    return "its values are not those of a calibration";
  return "";
}

}  // namespace

ColumnCalibration column_calibration(const Scene& s, const std::string& cache_dir) {
  ColumnCalibration out;
  const std::string key = entry_key(s);
  if (!cache_dir.empty()) {
    out.cache_file = (fs::path(cache_dir) / cache_name(s)).string();
    std::ifstream in(out.cache_file, std::ios::binary);
    std::error_code ec;
    const auto size = fs::file_size(out.cache_file, ec);
    if (in && !ec) {
      // An entry is about 200 bytes; a larger file is not one (and is not read into memory).
      std::string bytes(std::min<std::uintmax_t>(size, 4096), '\0');
      in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      bool ours = false;
      const std::string why = size > 4096 ? std::string("it is larger than an entry")
                                          : read_entry(bytes, key, out, ours);
      if (why.empty() && ours) {
        out.from_cache = true;
        return out;
      }
      if (!why.empty()) {
        fs::remove(out.cache_file, ec);
        out.problem = "calibration cache entry " + out.cache_file + " corrupt (" + why + "): " +
                      (ec ? "it could not be deleted (" + ec.message() + "); " : "deleted; ") +
                      "calibrated again";
      }
    }
  }
  const Scene col = calibration_column(s);
  const Calibration c = calibrate(col, table1_lambdas());
  out.lambda_fit = c.lambda_star_fit;
  out.lambda_root = c.lambda_star_root;
  out.a = c.fit.a;
  out.b = c.fit.b;
  out.r2 = c.fit.r2;
  out.particles = c.particles;
  if (!out.cache_file.empty()) {  // a cache that cannot be written is only a slower next run
    std::error_code ec;
    fs::create_directories(cache_dir, ec);
    remove_dead_temporaries(cache_dir);  // what a killed run left half written
    const std::string rest = key + "\n" + values_line(out) + "\n";
    try {
      write_atomically(out.cache_file,
                       [&](std::ostream& f) { f << kCalMagic << " " << crc32_of(rest) << "\n" << rest; });
    } catch (const OutputError&) {
    }
  }
  return out;
}

void resolve_calibration(Scene& s, const std::string& cache_dir) {
  if (s.dem.resolved) return;
  DemSettings& d = s.dem;
  std::ostringstream note;
  note << calibration_name(d.calibration) << ": ";
  const double given = d.lambdas.empty() ? NAN : d.lambdas.front();
  if (d.calibration != CalibrationPolicy::paper && std::isfinite(given))
    note << "(the scene's dem.lambda = " << num(given) << " is superseded) ";
  switch (d.calibration) {
    case CalibrationPolicy::paper:
      note << "lambda as given (" << num(d.lambda()) << "), E_bond = "
           << (d.bond_young ? num(*d.bond_young * 1e-9) + " GPa (dem.bond_young)" : "E");
      break;
    case CalibrationPolicy::column: {
      const ColumnCalibration c = column_calibration(s, cache_dir);
      d.calibration_problem = c.problem;
      d.lambdas = {c.lambda_fit};
      const Scene col = calibration_column(s);
      note << "lambda* = " << num(c.lambda_fit) << " from the " << num(col.geometry.width)
           << " x " << num(col.geometry.height) << " m axial column at this packing and spacing (eq. (12) fit a = " << num(c.a) << ", b = " << num(c.b)
           << ", r2 = " << num(c.r2, 6) << "; root on the model " << num(c.lambda_root)
           << (c.from_cache ? "; cached" : "") << "), E_bond = E";
      break;
    }
    case CalibrationPolicy::lattice:
    case CalibrationPolicy::section: {
      const LatticeMatch m = match_lattice(s);
      d.lambdas = {m.lambda};
      d.bond_young = m.bond_young;
      note << "lambda = " << num(m.lambda) << ", E_bond = " << num(m.bond_young / s.material.young)
           << " E: the homogenised lattice's " << m.matched << " are the material's (lattice nu_xy "
           << num(m.lattice.nu_xy(), 3) << ", G/E " << num(m.lattice.G() / s.material.young, 3)
           << ")";
      if (!m.plane.empty()) note << "; " << m.plane;
      if (d.calibration == CalibrationPolicy::lattice) break;
      const double a = s.dem.spacing;
      const bool hex = d.packing == Packing::hexagonal;
      const double pitch = hex ? hexagonal_row_pitch(s.geometry.height, a) : a;
      const int rows = static_cast<int>(std::lround(s.geometry.height / pitch));
      const int cols = static_cast<int>(std::lround(s.geometry.width / a));
      const double rel = pitch / a;
      d.edge_delta[0] = rows >= 3 ? section_delta(d.packing, m.lambda, rows, d.small_radius, rel)
                                  : 0.0;
      // The hexagonal packing's vertical sides are zig-zag: no bonds run along them.
      if (!hex)
        d.edge_delta[1] = cols >= 3 ? section_delta(d.packing, m.lambda, cols, d.small_radius, 1.0)
                                    : 0.0;
      note << "; edge row bonds at 1/2 - delta, the next rows' at 1 + delta (bottom/top: "
           << rows << " rows, delta " << num(d.edge_delta[0]);
      if (!hex) note << "; left/right: " << cols << " columns, delta " << num(d.edge_delta[1]);
      note << "), so the discrete section's area and second moment are the body's; clamped "
              "particles' rotations free";
      d.clamp_holds_rotation = false;
      break;
    }
  }
  // Every policy but the paper's clamps the hexagonal odd rows at the wall, not a radius inside
  // it (dem/README.md, "The clamp at the wall"); a no-op for the square packings.
  d.wall_anchors = d.calibration != CalibrationPolicy::paper;
  if (d.wall_anchors && d.packing == Packing::hexagonal)
    note << "; odd rows' end discs anchored to the supported walls by half row bonds";
  d.calibration_note = note.str();
  d.resolved = true;
}

double table2_lambda(Packing k) {
  switch (k) {
    case Packing::square: return 0.9088;
    case Packing::square_centered: return 0.7149;
    case Packing::hexagonal: return 0.6743;
  }
  return NAN;
}

}  // namespace bbm::dem

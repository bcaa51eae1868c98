// bbm transfer: the transfer table (compare/studies/transfer.h) and its charts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "compare/cli/commands.h"
#include "compare/cli/shared.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "compare/studies/transfer.h"

namespace bbm::compare {

using namespace cli;
namespace fs = std::filesystem;

namespace {
// "a,b,c" -> {"a", "b", "c"}; empty: {}.
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

// The items of a --option list, each one of `names` (InputError naming the option otherwise).
template <class T>
std::vector<T> pick(const std::string& option, const std::string& text,
                    const std::vector<std::pair<std::string, T>>& names) {
  std::vector<T> out;
  for (const std::string& item : split_list(text)) {
    auto it = std::find_if(names.begin(), names.end(),
                           [&](const auto& n) { return n.first == item; });
    if (it == names.end()) {
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n.first;
      throw InputError("command line", option, "\"" + item + "\" is not one of " + all);
    }
    out.push_back(it->second);
  }
  if (out.empty()) throw InputError("command line", option, "give one or more values");
  return out;
}

// --rows "5,10": whole numbers of rows across the depth.
std::vector<int> parse_rows(const std::string& text) {
  // Two rows or more make a body; 200 rows across the fixed beam's depth are already about
  // 280 000 particles (dem.max_particles refuses larger ones with its own message).
  std::vector<int> rows;
  for (const std::string& item : split_list(text)) {
    size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || n < 2 || n > 200)
      throw InputError("command line", "--rows",
                       "\"" + item + "\" is not a whole number in [2, 200]");
    rows.push_back(n);
  }
  if (rows.empty()) throw InputError("command line", "--rows", "give one or more values");
  return rows;
}

// The table's options from the command line's subsets.
TransferOptions transfer_options(const TransferCmdOptions& o) {
  const std::string cases = default_cases_dir();
  TransferOptions to;
  to.cache_dir = calibration_cache_dir();
  to.fem_cache_dir = default_fem_cache_dir();
  to.progress = !o.quiet;
  const std::vector<std::pair<std::string, std::string>> scene_files{
      {"fixed_beam", "fixed_beam.toml"}, {"cantilever", "cantilever.toml"},
      {"simply_supported", "simply_supported.toml"}, {"axial_mesh2", "axial_mesh2.toml"},
      {"deep_beam", "transfer/deep_beam.toml"}};
  // Asked by name only (not in the default five): the plane-strain row (issue 26).
  std::vector<std::pair<std::string, std::string>> named = scene_files;
  named.push_back({"fixed_beam_plane_strain", "transfer/fixed_beam_plane_strain.toml"});
  std::vector<std::string> files;
  if (!o.scenes.empty()) {
    files = pick("--scenes", o.scenes, named);
  } else {
    for (const auto& [name, f] : scene_files)
      if (!o.quick || name == "fixed_beam" || name == "deep_beam") files.push_back(f);
  }
  for (const std::string& f : files) to.scenes.push_back((fs::path(cases) / f).string());
  if (o.quick) to.rows = {5, 10};
  if (!o.packings.empty())
    to.packings = pick<Packing>("--packings", o.packings,
                                {{"square", Packing::square},
                                 {"square_centered", Packing::square_centered},
                                 {"hexagonal", Packing::hexagonal}});
  if (!o.policies.empty())
    to.policies = pick<CalibrationPolicy>("--policies", o.policies,
                                          {{"paper", CalibrationPolicy::paper},
                                           {"column", CalibrationPolicy::column},
                                           {"lattice", CalibrationPolicy::lattice},
                                           {"section", CalibrationPolicy::section}});
  if (!o.rows.empty()) to.rows = parse_rows(o.rows);
  return to;
}

// transfer.csv, the three charts and transfer.md in `dir`.
void write_transfer(const std::string& dir, const std::vector<TransferRow>& rows,
                    const std::string& md, double wall) {
  write_file_atomic((fs::path(dir) / "transfer.csv").string(), transfer_csv(rows));
  write_file_atomic((fs::path(dir) / "transfer.svg").string(), transfer_svg(rows));
  write_file_atomic((fs::path(dir) / "transfer_fibre_top.svg").string(), transfer_svg(rows, "top"));
  write_file_atomic((fs::path(dir) / "transfer_fibre_bottom.svg").string(),
                    transfer_svg(rows, "bottom"));
  write_file_atomic((fs::path(dir) / "transfer.md").string(),
                    "# Transfer table\n\nDEM/FEM against the converged FEM of the same body, "
                    "the FEM asked at the DEM's particles and windows (compare_case); the "
                    "policies are chosen before each solve (cases/README.md, dem.calibration). "
                    "Deflection: midspan particle nearest the centre (cantilever: the tip, "
                    "column: the top edge mean); fibres: the midspan fibre bands, two cells "
                    "wide and 1.5 row pitches deep from the top and bottom edges (dem/README.md, "
                    "\"Windows\"), judged; the one-cell edge windows beside them, not judged "
                    "(under the section policy they read 1 - delta/2 by construction). The "
                    "reference: Q4 to 2e-5 on the deflection, the bands and the midspan moment."
                    "\n\n" + md + "\nWall time " + fixed(wall, 1) + " s.\n");
}

}  // namespace

int cmd_transfer(const TransferCmdOptions& o, std::ostream& out) {
  const auto t0 = std::chrono::steady_clock::now();
  const TransferOptions to = transfer_options(o);
  const std::string dir = o.out_dir.empty()
                              ? (fs::path(build_dir_of_executable()) / "transfer").string()
                              : o.out_dir;
  ensure_dir(dir);
  const std::vector<TransferRow> rows = transfer_table(to, &out);
  const std::string md = transfer_md(rows);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_transfer(dir, rows, md, wall);
  if (!o.quiet) out << md;
  out << "transfer: " << rows.size() << " ratios in " << fixed(wall, 1) << " s; table in " << dir
      << "/transfer.md, charts transfer.svg, transfer_fibre_top.svg, transfer_fibre_bottom.svg\n";
  return 0;
}

}  // namespace bbm::compare

// Scene loading and validation (schema: cases/README.md).
//
// Every key is read through a TableReader that records which keys it used, so whatever is left
// over is an unknown key and an error. Every error names the file (with the line where the
// value stands, when toml++ knows it), the dotted key and the reason.
//
// parse_scene runs in phases (cases/scene_phases.h): the text's limits, the TOML document with
// the --set overrides, then each table read (cases/scene_read.cc) and the checks across tables
// (cases/scene_validate.cc) in one fixed order, the unknown top-level keys, and the magnitudes.
#include "scene.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "cases/scene_limits.h"
#include "cases/scene_phases.h"
#include "cases/scene_reader.h"

namespace bbm {

double estimated_particles(const Scene& s) {
  // (W/s + 1)(H/s + 1) discs, about twice that with the centre discs, 2/sqrt(3) times that in
  // hexagonal rows.
  return (s.geometry.width / s.dem.spacing + 1) * (s.geometry.height / s.dem.spacing + 1) *
         (s.dem.packing == Packing::square_centered ? 2.0 : 1.0) *
         (s.dem.packing == Packing::hexagonal ? 2.0 / std::sqrt(3.0) : 1.0);
}

long MemoryModel::default_budget_mib() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 16L * 1024;  // unknown: assume a 20 GiB machine
  return static_cast<long>(0.8 * static_cast<double>(pages) * static_cast<double>(page) /
                           (1024.0 * 1024.0));
}

double FemSettings::dofs_at(const Geometry& g, int degree, int level) {
  const double h = std::min(g.width, g.height);
  const double nx = std::max(1.0, std::round(g.width / h)) * std::pow(2.0, level);
  const double ny = std::max(1.0, std::round(g.height / h)) * std::pow(2.0, level);
  return 2.0 * (degree * nx + 1) * (degree * ny + 1);
}

Vec2 Scene::total_load() const {
  Vec2 f;
  for (Edge e : kAllEdges) {
    const EdgeLoad& l = load(e);
    if (!l.present) continue;
    f.x += l.line_load.x * geometry.edge_length(e);
    f.y += l.line_load.y * geometry.edge_length(e);
  }
  for (const PatchLoad& p : patches) {
    f.x += p.line_load.x * p.width;
    f.y += p.line_load.y * p.width;
  }
  return f;
}

using namespace scene_detail;

Override parse_override(const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set", assignment, "expected key=value");
  return {assignment.substr(0, eq), assignment.substr(eq + 1)};
}

namespace {

// The scene's TOML document, the --set overrides applied, and where its errors point.
struct Document {
  toml::table doc;
  Context ctx;
};

Document parse_document(const std::string& text, const std::string& file,
                        const std::vector<Override>& overrides) {
  Document d{{}, {file, {}}};
  try {
    d.doc = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    std::string where = file;
    if (e.source().begin.line > 0) where += ":" + std::to_string(e.source().begin.line);
    throw InputError(where, "", "not valid TOML: " + std::string(e.description()));
  }
  for (const Override& o : overrides) {
    apply_override(d.doc, o);
    d.ctx.overridden.insert(o.key);
  }
  return d;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& file,
                  const std::vector<Override>& overrides) {
  check_scene_text(text, file);  // before the parser recurses (cases/scene_limits.h)
  for (const Override& o : overrides) check_override_key(o.key);
  const Document d = parse_document(text, file, overrides);

  Scene s;
  s.file = file;
  TableReader root(d.doc, "", d.ctx);
  const SceneInput in{d.doc, d.ctx, root};
  read_identity(in, s);
  read_geometry(in, s);
  read_material(in, s);
  read_supports(in, s);
  check_supports_hold(in, s);
  read_loads(in, s);
  check_some_load(in, s);
  read_dem(in, s);
  warn_unused_dem_keys(in, s);
  check_dem_solver_takes_bearings(in, s);
  check_particle_budget(in, s);
  read_fem(in, s);
  check_stiffness_plane(in, s);
  check_fem_first_level(in, s);
  read_analytic(in, s);
  check_analytic(in, s);
  read_paper(in, s);
  read_gates(in, s);
  read_compare(in, s);
  check_memory_budget(in, s);
  root.finish();
  check_magnitudes(s, [&](const std::string& key, const std::string& why) { d.ctx.fail(key, why); });
  return s;
}

Scene load_scene(const std::string& path, const std::vector<Override>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "", "is a directory, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the scene file");
  // Read at most one byte past the limit: /dev/zero or a 100 MB file is refused, not slurped.
  std::string text(kMaxSceneBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw InputError(path, "", "cannot read the scene file (is it a directory?)");
  text.resize(static_cast<std::size_t>(in.gcount()));
  return parse_scene(text, path, overrides);
}

}  // namespace bbm

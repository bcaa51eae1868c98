// The FEM level cache (fem.h, LevelCache): one solve per distinct continuum problem.
//
// A level's solution depends only on what the FEM reads: the rectangle, the material, the
// supports (edges and bearings), the loads (edges and patches), the FEM options (degree, plane
// stress or strain, the direct solver) and the code. The DEM (dem.*) moves none of it. What is
// asked of a solution does depend on the DEM (the particles, the windows, the DEM's own values
// for the field errors), so the cache holds the solution and never an answer: every question is
// asked again of the cached fields, on every level, and gets the study's verdict as if solved.
// No deal.II here.
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "cases/errors.h"
#include "fem_reference/fem.h"

#ifndef BBM_VERSION
#define BBM_VERSION "unknown"
#endif

namespace bbm::fem {

namespace fs = std::filesystem;

namespace {

void put(std::ostringstream& o, const char* name, double v) {
  o << name << '=' << std::setprecision(17) << v << ';';
}

// 64-bit FNV-1a: the file name of an entry; the full key is stored in the entry and compared.
std::string fnv_hex(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The code's version: the project version and the running executable's size and modification
// time (any change to the code relinks it). Computed once.
const std::string& code_stamp() {
  static const std::string stamp = [] {
    std::ostringstream o;
    o << "version=" << BBM_VERSION << ';';
    struct stat st {};
    if (::stat("/proc/self/exe", &st) == 0)
      o << "exe=" << st.st_size << ':' << st.st_mtim.tv_sec << '.' << st.st_mtim.tv_nsec << ';';
    return o.str();
  }();
  return stamp;
}

constexpr char kMagic[8] = {'B', 'B', 'M', 'F', 'E', 'M', '0', '2'};

template <class T>
void wr(std::ostream& o, const T& v) {
  o.write(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
bool rd(std::istream& i, T& v) {
  return static_cast<bool>(i.read(reinterpret_cast<char*>(&v), sizeof v));
}
void wr_str(std::ostream& o, const std::string& s) {
  wr(o, static_cast<uint64_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}
bool rd_str(std::istream& i, std::string& s) {
  uint64_t n = 0;
  if (!rd(i, n) || n > (1ull << 30)) return false;
  s.resize(n);
  return static_cast<bool>(i.read(s.data(), static_cast<std::streamsize>(n)));
}
template <class T>
void wr_vec(std::ostream& o, const std::vector<T>& v) {
  wr(o, static_cast<uint64_t>(v.size()));
  o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
bool rd_vec(std::istream& i, std::vector<T>& v) {
  uint64_t n = 0;
  if (!rd(i, n) || n > (1ull << 32)) return false;
  v.resize(n);
  return static_cast<bool>(
      i.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T))));
}

// Write through a temporary file and a rename: a reader (another process sharing the cache)
// sees a whole entry or none.
void atomic_copy_or_write(const fs::path& to, const std::function<void(std::ostream&)>& body) {
  const fs::path tmp = to.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    if (!o) return;  // a cache that cannot be written is no cache, never an error
    body(o);
    if (!o) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return;
    }
  }
  std::error_code ec;
  fs::rename(tmp, to, ec);
  if (ec) fs::remove(tmp, ec);
}

}  // namespace

std::string continuum_key(const Scene& s, const SolveOptions& o) {
  std::ostringstream k;
  put(k, "W", s.geometry.width);
  put(k, "H", s.geometry.height);
  put(k, "b", s.geometry.thickness);
  put(k, "E", s.material.young);
  put(k, "nu", s.material.poisson);
  // Absent from the isotropic keys, which stay as they were.
  if (const auto& C = s.material.stiffness)
    for (int i = 0; i < 4; ++i) put(k, ("C" + std::to_string(i)).c_str(), (*C)[i]);
  for (Edge e : kAllEdges) {
    k << "support." << edge_name(e) << '=' << support_name(s.support(e)) << ';';
    const EdgeLoad& l = s.load(e);
    if (l.present) {
      k << "load." << edge_name(e) << ';';
      put(k, "qx", l.line_load.x);
      put(k, "qy", l.line_load.y);
    }
  }
  for (const Bearing& b : s.bearings) {
    k << "bearing." << edge_name(b.edge) << '.' << support_name(b.holds) << ';';
    put(k, "at", b.at);
    put(k, "w", b.width);
  }
  for (const PatchLoad& p : s.patches) {
    k << "patch." << edge_name(p.edge) << ';';
    put(k, "at", p.at);
    put(k, "w", p.width);
    put(k, "qx", p.line_load.x);
    put(k, "qy", p.line_load.y);
  }
  k << "degree=" << o.degree << ";plane=" << (o.plane_strain ? "strain" : "stress")
    << ";solver=" << o.direct_solver << ";adaptive=" << o.adaptive << ';' << code_stamp();
  return k.str();
}

LevelCache::LevelCache(std::string dir, std::string key)
    : dir_(std::move(dir)), key_(std::move(key)), stem_(fnv_hex(key_)) {}

std::string LevelCache::path(int level, const char* ext) const {
  return (fs::path(dir_) / (stem_ + "_L" + std::to_string(level) + ext)).string();
}

std::optional<LevelSolution> LevelCache::load(int level, double thickness) const {
  std::ifstream in(path(level, ".bin"), std::ios::binary);
  if (!in) return std::nullopt;
  char magic[8];
  std::string key;
  if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0 || !rd_str(in, key) || key != key_)
    return std::nullopt;  // another problem under the same hash, or another format: not ours
  LevelSolution ls;
  int32_t lv = 0, cells = 0, ranks = 0, iters = 0, degree = 0;
  int64_t dofs = 0;
  CellField f;
  if (!rd(in, lv) || !rd(in, dofs) || !rd(in, cells) || !rd(in, ranks) || !rd(in, iters) ||
      !rd(in, ls.wall_s) || !rd(in, ls.kelly_estimate) || !rd(in, ls.backward_error) ||
      !rd(in, ls.refinement_change) || !rd(in, ls.condition_estimate) || !rd_str(in, ls.solver) ||
      !rd(in, degree) || !rd_vec(in, f.nodes) || !rd_vec(in, f.box) || !rd_vec(in, f.values))
    return std::nullopt;
  if (lv != level || f.values.size() != f.box.size() * kComponents * f.nodes.size() * f.nodes.size())
    return std::nullopt;
  ls.level = lv;
  ls.dofs = dofs;
  ls.cells = cells;
  ls.ranks = ranks;
  ls.iterations = iters;
  f.degree = degree;
  ls.sampler = Sampler(std::move(f), thickness);
  return ls;
}

void LevelCache::save(const LevelSolution& ls) const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return;
  const CellField& f = ls.sampler.field();
  atomic_copy_or_write(path(ls.level, ".bin"), [&](std::ostream& o) {
    o.write(kMagic, 8);
    wr_str(o, key_);
    wr(o, static_cast<int32_t>(ls.level));
    wr(o, static_cast<int64_t>(ls.dofs));
    wr(o, static_cast<int32_t>(ls.cells));
    wr(o, static_cast<int32_t>(ls.ranks));
    wr(o, static_cast<int32_t>(ls.iterations));
    wr(o, ls.wall_s);
    wr(o, ls.kelly_estimate);
    // The solve's own evidence (issue 10): the verdicts' round-off floor is cond(K) eps, so a
    // cached level must judge exactly as the solve did.
    wr(o, ls.backward_error);
    wr(o, ls.refinement_change);
    wr(o, ls.condition_estimate);
    wr_str(o, ls.solver);
    wr(o, static_cast<int32_t>(f.degree));
    wr_vec(o, f.nodes);
    wr_vec(o, f.box);
    wr_vec(o, f.values);
  });
}

bool LevelCache::copy_vtu(int level, const std::string& to) const {
  // The .vtu of a level is stored beside its fields with the key in a side file, so a stale one
  // under a colliding hash is never copied.
  std::ifstream k(path(level, ".vtukey"), std::ios::binary);
  std::string key((std::istreambuf_iterator<char>(k)), std::istreambuf_iterator<char>());
  if (!k.good() && !k.eof()) return false;
  if (key != key_) return false;
  std::ifstream in(path(level, ".vtu"), std::ios::binary);
  if (!in) return false;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) return false;
  bool ok = false;
  atomic_copy_or_write(to, [&](std::ostream& o) {
    o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    ok = true;
  });
  return ok && fs::exists(to);
}

void LevelCache::save_vtu(int level, const std::string& from) const {
  std::ifstream in(from, std::ios::binary);
  if (!in) return;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  atomic_copy_or_write(path(level, ".vtu"), [&](std::ostream& o) {
    o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
  atomic_copy_or_write(path(level, ".vtukey"), [&](std::ostream& o) { o << key_; });
}

}  // namespace bbm::fem

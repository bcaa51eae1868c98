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
#include <cmath>
#include <fcntl.h>
#include <sys/file.h>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "cases/errors.h"
#include "cases/files.h"
#include "fem_reference/fem.h"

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

// Format 03: magic (8 bytes) | payload length (uint64) | zlib CRC-32 of the payload (uint32) |
// payload. The payload holds the key (which names the code version, cases/files.h) and the
// level. A reader checks the file's size against the stated length, the checksum, and every
// length inside the payload against the bytes left before it allocates anything.
constexpr char kMagic[8] = {'B', 'B', 'M', 'F', 'E', 'M', '0', '3'};
constexpr char kVtuMagic[] = "BBMVTU03";
constexpr std::size_t kHeader = 8 + 8 + 4;

template <class T>
void wr(std::ostream& o, const T& v) {
  o.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void wr_str(std::ostream& o, const std::string& s) {
  wr(o, static_cast<uint64_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}
template <class T>
void wr_vec(std::ostream& o, const std::vector<T>& v) {
  wr(o, static_cast<uint64_t>(v.size()));
  o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

// Reads a payload already in memory; a length beyond the bytes left fails before any resize.
class Cursor {
 public:
  explicit Cursor(const std::string& b) : b_(b) {}
  template <class T>
  bool rd(T& v) {
    if (b_.size() - pos_ < sizeof v) return false;
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return true;
  }
  bool rd_str(std::string& s) {
    uint64_t n = 0;
    if (!rd(n) || n > b_.size() - pos_) return false;
    s.assign(b_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  template <class T>
  bool rd_vec(std::vector<T>& v) {
    uint64_t n = 0;
    if (!rd(n) || n > (b_.size() - pos_) / sizeof(T)) return false;
    v.resize(n);
    std::memcpy(v.data(), b_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  bool at_end() const { return pos_ == b_.size(); }

 private:
  const std::string& b_;
  std::size_t pos_ = 0;
};

// The whole file, or nullopt when it does not exist or cannot be read.
std::optional<std::string> slurp(const fs::path& p) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec) return std::nullopt;
  std::ifstream in(p, std::ios::binary);
  if (!in) return std::nullopt;
  std::string bytes(size, '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) return std::nullopt;
  return bytes;
}

// Write through a temporary file and a rename (cases/files.h): a reader (another process
// sharing the cache) sees a whole entry or none. A cache that cannot be written is no cache,
// never an error.
void atomic_copy_or_write(const fs::path& to, const std::function<void(std::ostream&)>& body) {
  try {
    write_atomically(to.string(), body);
  } catch (const OutputError&) {
  }
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// An advisory lock on the cache folder (flock on its .lock file): shared while an entry is
// read, exclusive while one is written or a corrupt one deleted, so that a process never
// deletes the good entry another has just written in place of a corrupt one.
class FolderLock {
 public:
  FolderLock(const std::string& dir, bool exclusive) {
    fd_ = ::open((fs::path(dir) / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) fd_ = ::open((fs::path(dir) / ".lock").c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ >= 0) ::flock(fd_, exclusive ? LOCK_EX : LOCK_SH);  // a read-only folder: no lock
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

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
    << ";solver=" << o.direct_solver << ";adaptive=" << o.adaptive << ';' << code_version();
  return k.str();
}

LevelCache::LevelCache(std::string dir, std::string key)
    : dir_(std::move(dir)), key_(std::move(key)), stem_(fnv_hex(key_)) {
  remove_dead_temporaries(dir_);  // what a killed run left half written
}

std::string LevelCache::path(int level, const char* ext) const {
  return (fs::path(dir_) / (stem_ + "_L" + std::to_string(level) + ext)).string();
}

void LevelCache::corrupt(const std::string& file, const std::string& why) const {
  std::error_code ec;
  {
    FolderLock lock(dir_, true);
    fs::remove(file, ec);
  }
  problems_.push_back("FEM cache entry " + file + " corrupt (" + why + "): " +
                      (ec ? "it could not be deleted (" + ec.message() + "); " : "deleted; ") +
                      "the level is solved again");
}

std::optional<LevelSolution> LevelCache::load(int level, double thickness) const {
  const std::string file = path(level, ".bin");
  std::optional<std::string> bytes;
  {
    FolderLock lock(dir_, false);
    bytes = slurp(file);
  }
  if (!bytes) return std::nullopt;  // not cached
  const std::string& b = *bytes;
  if (b.size() < kHeader || std::memcmp(b.data(), kMagic, 8) != 0) {
    corrupt(file, b.size() < kHeader ? "shorter than its header" : "not of format 03");
    return std::nullopt;
  }
  uint64_t length = 0;
  uint32_t crc = 0;
  std::memcpy(&length, b.data() + 8, 8);
  std::memcpy(&crc, b.data() + 16, 4);
  if (length != b.size() - kHeader) {
    corrupt(file, "it states " + std::to_string(length) + " payload bytes and holds " +
                      std::to_string(b.size() - kHeader));
    return std::nullopt;
  }
  const std::string payload = b.substr(kHeader);
  if (crc32_of(payload) != crc) {
    corrupt(file, "its CRC-32 does not match its bytes");
    return std::nullopt;
  }
  Cursor in(payload);
  std::string key;
  if (!in.rd_str(key)) {
    corrupt(file, "no key");
    return std::nullopt;
  }
  if (key != key_) return std::nullopt;  // another problem under the same hash: not ours
  LevelSolution ls;
  int32_t lv = 0, cells = 0, ranks = 0, iters = 0, degree = 0;
  int64_t dofs = 0;
  CellField f;
  const bool read = in.rd(lv) && in.rd(dofs) && in.rd(cells) && in.rd(ranks) && in.rd(iters) &&
                    in.rd(ls.wall_s) && in.rd(ls.kelly_estimate) && in.rd(ls.backward_error) &&
                    in.rd(ls.refinement_change) && in.rd(ls.condition_estimate) &&
                    in.rd_str(ls.solver) && in.rd(degree) && in.rd_vec(f.nodes) &&
                    in.rd_vec(f.box) && in.rd_vec(f.values) && in.at_end();
  // What a solve can produce (the checksum already matched: this catches a forged entry whose
  // checksum was made to match, and an entry written by a broken build).
  const bool sane = read && lv == level && dofs > 0 && cells > 0 && ranks >= 1 && degree >= 1 &&
                    degree <= 8 && f.nodes.size() == static_cast<size_t>(degree) + 1 &&
                    f.box.size() == static_cast<size_t>(cells) &&
                    f.values.size() == f.box.size() * kComponents * f.nodes.size() * f.nodes.size() &&
                    std::isfinite(ls.wall_s) && ls.wall_s >= 0 && all_finite(f.values) &&
                    all_finite(f.nodes) && !(ls.condition_estimate < 1.0);
  if (!sane) {
    corrupt(file, read ? "its values are not those of a solved level" : "its payload is cut short");
    return std::nullopt;
  }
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
  std::ostringstream o(std::ios::binary);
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
  const std::string payload = o.str();
  FolderLock lock(dir_, true);
  atomic_copy_or_write(path(ls.level, ".bin"), [&](std::ostream& out) {
    out.write(kMagic, 8);
    wr(out, static_cast<uint64_t>(payload.size()));
    wr(out, crc32_of(payload));
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  });
}

// The .vtu of a level is stored beside its fields, with a side file that holds the format, the
// .vtu's size and CRC-32, and the key: a stale, truncated or foreign file is never delivered.
bool LevelCache::copy_vtu(int level, const std::string& to) const {
  const std::string keyfile = path(level, ".vtukey"), vtu = path(level, ".vtu");
  std::optional<std::string> side, bytes;
  {
    FolderLock lock(dir_, false);
    side = slurp(keyfile);
    if (side) bytes = slurp(vtu);
  }
  if (!side) return false;  // not cached
  std::istringstream in(*side);
  std::string magic, key;
  uint64_t size = 0;
  uint32_t crc = 0;
  in >> magic >> size >> crc;
  in.get();  // the newline before the key
  std::getline(in, key, '\0');
  std::string why;
  if (magic != kVtuMagic || !in.eof())
    why = "its side file is not of format 03";
  else if (key.empty())
    why = "its side file holds no key";
  else if (key != key_)
    return false;  // another problem under the same hash
  else if (!bytes)
    why = "the .vtu is missing";
  else if (bytes->size() != size)
    why = "the .vtu has " + std::to_string(bytes->size()) + " bytes, its side file says " +
          std::to_string(size);
  else if (crc32_of(*bytes) != crc)
    why = "the .vtu's CRC-32 does not match";
  if (!why.empty()) {
    corrupt(keyfile, why);
    std::error_code ec;
    FolderLock lock(dir_, true);
    fs::remove(vtu, ec);
    return false;
  }
  bool ok = false;
  atomic_copy_or_write(to, [&](std::ostream& o) {
    o.write(bytes->data(), static_cast<std::streamsize>(bytes->size()));
    ok = true;
  });
  return ok && fs::exists(to);
}

void LevelCache::save_vtu(int level, const std::string& from) const {
  const std::optional<std::string> bytes = slurp(from);
  if (!bytes) return;
  FolderLock lock(dir_, true);
  atomic_copy_or_write(path(level, ".vtu"), [&](std::ostream& o) {
    o.write(bytes->data(), static_cast<std::streamsize>(bytes->size()));
  });
  atomic_copy_or_write(path(level, ".vtukey"), [&](std::ostream& o) {
    o << kVtuMagic << ' ' << bytes->size() << ' ' << crc32_of(*bytes) << '\n' << key_;
  });
}

}  // namespace bbm::fem

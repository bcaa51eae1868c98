// Bounds on what a scene file may be, checked before the TOML parser or any solver sees it.
//
// The parser (toml++) recurses once per dotted-key part and per nested table it builds, so a
// 70 KB header of 35 000 parts overflowed the stack (exit 139) before any key was read. These
// limits are far above anything the schema uses (its deepest key has three parts, its deepest
// value two levels of nesting: cases/README.md, "Limits") and far below what the stack holds.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace bbm {

struct Scene;

inline constexpr std::size_t kMaxSceneBytes = 1u << 20;  // 1 MiB: the largest shipped scene is 4 KB
inline constexpr int kMaxKeyParts = 16;     // parts of one dotted key or table header
inline constexpr int kMaxValueNesting = 32;  // arrays and inline tables inside one another
inline constexpr std::size_t kMaxSceneNameLength = 100;

// Throws InputError(file:line, ...) when `text` exceeds kMaxSceneBytes, a key or header has
// more than kMaxKeyParts parts, or values nest deeper than kMaxValueNesting. A lexical scan
// that knows strings, comments, keys and values; it never recurses.
void check_scene_text(const std::string& text, const std::string& file);

// The same key-part bound for a --set key.
void check_override_key(const std::string& key);

// A scene name is a name, not a path: letters, digits, '_', '-' and '.', not leading '.', 1 to
// kMaxSceneNameLength characters. It becomes the default output folder build/run/<name>/ and
// the stem of every output file, so nothing else may reach the file system through it.
// Returns the reason it is not one, or "" when it is.
std::string scene_name_problem(const std::string& name);
// `text` in double quotes for a one-line message: control bytes and quotes escaped (\n, \xNN).
std::string quoted(const std::string& text);

// The solvers form products of the inputs (stiffness E b, forces q L, their squares in norms
// and energies): each such scale must lie in [kMinScale, kMaxScale], so that no product
// overflows or underflows in double precision (1e308). E = 1e308 once gave "backward error =
// 0" and exit 3; now it is bad input naming the key and the limit.
inline constexpr double kMaxScale = 1e100, kMinScale = 1e-100;
// `fail(key, reason)` throws (the reader's, so a --set key is named as such).
void check_magnitudes(const Scene& s,
                      const std::function<void(const std::string&, const std::string&)>& fail);

}  // namespace bbm

// Files the suite writes: outputs replaced atomically, and what a cache entry needs to be
// trusted (the code that wrote it and a checksum of its bytes).
//
// The suite keeps two caches (the FEM levels, fem_reference/cache.cc; the column calibration,
// dem/policy.cc). An entry is taken only when its format, the code version and its key match
// and zlib's CRC-32 of its payload agrees; anything else is a corrupt entry, reported, deleted
// and solved again (issue 23: 2 000 bit flips in a level once changed 19 numbers with exit 0).
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

namespace bbm {

// zlib's CRC-32 of the bytes.
std::uint32_t crc32_of(const std::string& bytes);

// The code's version: the project version and the running executable's size and modification
// time (any change to the code relinks it). Computed once per process.
const std::string& code_version();

// Write `path` through PATH.tmp.<pid> and a rename, so a reader sees the old file or the whole
// new one, never a part. A failure throws OutputError with the operating system's reason, and
// leaves no temporary file behind.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& body);

// Remove the NAME.tmp.<pid> files in `dir` whose process is gone (a run killed while writing):
// the only files of a folder this deletes. Errors are ignored (a cache is only a cache).
void remove_dead_temporaries(const std::string& dir);

}  // namespace bbm

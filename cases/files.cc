#include "cases/files.h"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include "cases/errors.h"

#ifndef BBM_VERSION
#define BBM_VERSION "unknown"
#endif

namespace bbm {

std::uint32_t crc32_of(const std::string& bytes) {
  uLong c = ::crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed it in pieces below 4 GiB.
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const uInt n = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    c = ::crc32(c, reinterpret_cast<const Bytef*>(p), n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

const std::string& code_version() {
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

void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& body) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(path, "cannot create the output file", std::strerror(errno));
  errno = 0;
  try {
    body(out);
  } catch (...) {  // the body refused (non-finite values, say): no temporary stays behind
    out.close();
    std::remove(tmp.c_str());
    throw;
  }
  out.flush();
  if (!out) {
    const std::string why = errno ? std::strerror(errno) : "the stream failed";
    out.close();
    std::remove(tmp.c_str());
    throw OutputError(path, "writing the output file failed", why);
  }
  out.close();
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw OutputError(path, "cannot move the output file into place", why);
  }
}

void remove_dead_temporaries(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const auto at = name.rfind(".tmp.");
    if (at == std::string::npos) continue;
    const std::string pid = name.substr(at + 5);
    if (pid.empty() || pid.size() > 9 ||
        !std::all_of(pid.begin(), pid.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    // kill(pid, 0) fails with ESRCH only when no such process exists.
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove(it->path(), rm);
    }
  }
}

}  // namespace bbm

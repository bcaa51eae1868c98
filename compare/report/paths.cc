#include "compare/report/paths.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <unistd.h>

#include "cases/errors.h"

namespace bbm::compare {

namespace fs = std::filesystem;

std::string build_dir_of_executable() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path build = exe.parent_path().parent_path();
  if (exe.parent_path().filename() != "bin" || !fs::exists(build / "CMakeCache.txt", ec))
    return "";
  return build.string();
}

std::string source_dir_of_build(const std::string& build_dir) {
  if (build_dir.empty()) return "";
  std::ifstream in(fs::path(build_dir) / "CMakeCache.txt");
  const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return line.substr(key.size());
  return "";
}

namespace {
[[noreturn]] void no_default(const std::string& option, const std::string& what) {
  throw InputError(option, "",
                   "no default " + what + ": this bbm does not sit in a build folder "
                   "(<build>/bin/bbm beside CMakeCache.txt); give " + option + " DIR");
}
}  // namespace

std::string default_run_dir(const std::string& case_name) {
  const std::string b = build_dir_of_executable();
  if (b.empty()) no_default("--out", "output folder");
  return (fs::path(b) / "run" / case_name).string();
}

std::string default_verify_dir() {
  const std::string b = build_dir_of_executable();
  if (b.empty()) no_default("--out", "output folder");
  return (fs::path(b) / "verify").string();
}

std::string default_fem_cache_dir() {
  const std::string b = build_dir_of_executable();
  return b.empty() ? "" : (fs::path(b) / "cache" / "fem").string();
}

std::string default_cases_dir() {
  const std::string src = source_dir_of_build(build_dir_of_executable());
  if (src.empty()) no_default("--cases", "folder of scenes");
  return (fs::path(src) / "cases").string();
}

std::vector<std::string> previous_outputs(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "results.json");
  if (!in) return {};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return {};  // not ours, or damaged: leave everything as it is
  }
  if (!j.is_array()) return {};
  std::set<std::string> names{"results.json", "results.csv", "report.md", "calibration.json",
                              "accuracy_vs_cost.png"};
  for (const auto& c : j)
    if (c.is_object() && c.contains("files") && c["files"].is_array())
      for (const auto& f : c["files"])
        if (f.is_string()) names.insert(f.get<std::string>());
  std::vector<std::string> out;
  for (const std::string& n : names) {
    // Only plain names inside the folder: a manifest never reaches outside it.
    if (n.empty() || n.find('/') != std::string::npos || n == "." || n == "..") continue;
    out.push_back((fs::path(dir) / n).string());
  }
  return out;
}

std::string relative_to(const std::string& path, const std::string& dir) {
  const fs::path p(path), d(dir);
  if (p.parent_path() == d || fs::weakly_canonical(p).parent_path() == fs::weakly_canonical(d))
    return p.filename().string();
  return path;
}

std::string calibration_cache_dir() {
  const std::string b = build_dir_of_executable();
  return b.empty() ? std::string() : (fs::path(b) / "calibration").string();
}

}  // namespace bbm::compare

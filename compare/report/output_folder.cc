#include "compare/report/output_folder.h"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <set>
#include <sys/file.h>
#include <unistd.h>

#include "cases/errors.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "fem_reference/stack.h"

namespace bbm::compare {

namespace fs = std::filesystem;

namespace {

constexpr char kStagingPrefix[] = ".bbm-staging.";
constexpr char kOwner[] = ".bbm-owner";            // the pid of the run that stages here
constexpr char kCommitting[] = ".bbm-committing";  // its files are complete: roll forward

// The same name on every rank of one mpirun (the launcher's job id; ranks of one launch also
// share a parent), the pid in a plain process.
std::string staging_id() {
  if (fem::stack::size() <= 1) return std::to_string(::getpid());
  std::string id;
  for (const char* v : {"PMIX_NAMESPACE", "OMPI_MCA_ess_base_jobid", "OMPI_MCA_orte_ess_jobid"})
    if (const char* e = std::getenv(v); e && *e) {
      id = e;
      break;
    }
  if (id.empty()) id = "ppid" + std::to_string(::getppid());
  for (char& c : id)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return "mpi_" + id.substr(0, 60);
}

bool process_gone(const std::string& pid_text) {
  if (pid_text.empty() || pid_text.size() > 9 ||
      !std::all_of(pid_text.begin(), pid_text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;  // not a mark this code wrote: leave it
  return ::kill(static_cast<pid_t>(std::stol(pid_text)), 0) != 0 && errno == ESRCH;
}

std::string read_mark(const fs::path& p) {
  std::ifstream in(p);
  std::string s;
  in >> s;
  return s;
}

void move_or_throw(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) throw OutputError(to.string(), "cannot move the output file into place", ec.message());
}

// The staged files into the target, the manifest last; then the old outputs the new run did not
// replace. Idempotent: a run killed half way is finished by the next one (clean_dead_staging).
void roll_forward(const fs::path& target, const fs::path& staging) {
  std::set<std::string> old_outputs;
  for (const std::string& f : previous_outputs(target.string()))  // results.json is still old
    old_outputs.insert(fs::path(f).filename().string());
  std::set<std::string> staged;
  std::error_code ec;
  for (fs::directory_iterator it(staging, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name != kOwner && name != kCommitting && it->is_regular_file()) staged.insert(name);
  }
  if (ec) throw OutputError(staging.string(), "cannot list the staged outputs", ec.message());
  for (const std::string& name : staged)
    if (name != "results.json") move_or_throw(staging / name, target / name);
  for (const std::string& name : old_outputs)
    if (!staged.count(name)) fs::remove(target / name, ec);  // missing is fine
  if (staged.count("results.json")) move_or_throw(staging / "results.json", target / "results.json");
  fs::remove_all(staging, ec);  // only the marks are left
}

}  // namespace

void clean_dead_staging(const std::string& target, const std::string& keep) {
  std::error_code ec;
  std::vector<fs::path> found;
  for (fs::directory_iterator it(target, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename().string().rfind(kStagingPrefix, 0) == 0 && it->path() != keep &&
        it->is_directory())
      found.push_back(it->path());
  for (const fs::path& s : found) {
    const std::string owner = read_mark(s / kOwner);
    if (owner.empty() && fs::is_empty(s, ec)) {  // killed between making it and marking it
      fs::remove(s, ec);
      continue;
    }
    if (!process_gone(owner)) continue;  // alive, or not a folder of ours
    if (fs::exists(s / kCommitting))
      roll_forward(target, s);
    else
      fs::remove_all(s, ec);  // a run killed before its files were complete
  }
}

OutputFolder::OutputFolder(const std::string& target, const std::string& option, bool root,
                           const std::function<void(const std::string&)>& on_wait)
    : root_(root) {
  std::error_code ec;
  // Symlinks resolved: the folder is where the files really land.
  target_ = fs::weakly_canonical(fs::absolute(target), ec).string();
  if (ec || target_.empty()) target_ = fs::absolute(target).string();
  if (root_) ensure_dir(target_);
  staging_ = (fs::path(target_) / (kStagingPrefix + staging_id())).string();
  if (!root_) {
    fs::create_directories(staging_, ec);  // rank 0 may not have made it yet
    return;
  }
  // The lock is on the folder itself (flock takes a directory's descriptor): no lock file, and
  // the folder keeps its inode for good, so every run locks the same object.
  lock_fd_ = ::open(target_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lock_fd_ < 0)
    throw InputError(option, target, std::string("cannot open the folder to lock it (") +
                                         std::strerror(errno) + ")");
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    if (on_wait) on_wait("waiting for another run writing into " + target_ + " to finish");
    while (::flock(lock_fd_, LOCK_EX) != 0 && errno == EINTR) {
    }
  }
  clean_dead_staging(target_, staging_);
  fs::remove_all(staging_, ec);  // a dead run of the same id (a reused pid)
  fs::create_directories(staging_, ec);
  if (ec) throw InputError(option, target, "cannot create the staging folder (" + ec.message() + ")");
  write_file_atomic((fs::path(staging_) / kOwner).string(), std::to_string(::getpid()) + "\n");
}

void OutputFolder::commit() {
  if (!root_ || committed_) return;
  write_file_atomic((fs::path(staging_) / kCommitting).string(), "");
  roll_forward(target_, staging_);
  committed_ = true;
}

std::string OutputFolder::final_paths(std::string text) const {
  for (auto at = text.find(staging_); at != std::string::npos; at = text.find(staging_, at))
    text.replace(at, staging_.size(), target_);
  return text;
}

OutputFolder::~OutputFolder() {
  if (root_ && !committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
}

}  // namespace bbm::compare

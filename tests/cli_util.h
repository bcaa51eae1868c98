// Running the bbm binary from a test (BBM_CLI, defined by tests/CMakeLists.txt): through the
// shell with its output captured, or spawned with an environment of the test's choosing.
#pragma once

#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "test_util.h"

extern char** environ;

namespace bbm::test {

struct Outcome {
  int code = -1;
  std::string out, err;
};

// The bbm binary with `args` (shell-quoted), after `prefix` (e.g. "cd DIR && "), stdout and
// stderr captured.
inline Outcome cli(const std::string& args, const std::string& prefix = "") {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("bbm_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string o = (dir / "out").string(), e = (dir / "err").string();
  const std::string cmd = prefix + std::string(BBM_CLI) + " " + args + " >" + o + " 2>" + e;
  const int status = std::system(cmd.c_str());
  Outcome r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

// Start bbm with `args`; with `silent`, its stdout and stderr go to /dev/null; `env` (NAME=value
// entries) replaces the environment when given. Returns the pid, or -1.
inline pid_t spawn_bbm(std::vector<std::string> args, bool silent = true,
                       const std::vector<std::string>* env = nullptr) {
  args.insert(args.begin(), BBM_CLI);
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_copy = env ? *env : std::vector<std::string>{};
  for (auto& e : env_copy) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (silent) {
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = -1;
  if (posix_spawn(&pid, BBM_CLI, &fa, nullptr, argv.data(), env ? envp.data() : environ) != 0)
    pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Its exit code once it ends (-1 when a signal ended it).
inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace bbm::test

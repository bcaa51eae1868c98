// Typed exceptions shared by every library of the suite.
//
// Library code never prints and never exits: it throws one of these, carrying what went wrong,
// where (file and key, or the solver) and why. Only the CLI turns them into one line and an
// exit code (2 for bad input, 3 for a solver that failed, 4 for an output that could not be
// written).
#pragma once

#include <stdexcept>
#include <string>

namespace bbm {

// Base of every error the suite throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad input: a scene file, a --set override or a command-line value. `file` is the scene path
// (or "--set", or "command line"), `key` the dotted scene key, `reason` a sentence fragment.
class InputError : public Error {
 public:
  InputError(std::string file, std::string key, std::string reason)
      : Error(format(file, key, reason)),
        file_(std::move(file)),
        key_(std::move(key)),
        reason_(std::move(reason)) {}

  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  static std::string format(const std::string& file, const std::string& key,
                            const std::string& reason) {
    std::string s = file;
    if (!key.empty()) s += (s.empty() ? "" : ": ") + key;
    return s + ": " + reason;
  }
  std::string file_, key_, reason_;
};

// The model is well formed as input but cannot be solved as posed: an unbonded particle, a
// cluster without supports, supports that leave a rigid-body mode.
class MechanismError : public Error {
 public:
  using Error::Error;
};

// A solver ran and failed: a factorisation that broke down, an iteration that did not converge,
// an explicit run that became unstable.
class SolverError : public Error {
 public:
  using Error::Error;
};

// An output that could not be written: the path and the operating system's reason (errno's
// text: "No space left on device", "Permission denied"). Exit code 4, not 2: the input was fine.
class OutputError : public Error {
 public:
  OutputError(const std::string& path, const std::string& what, const std::string& os_reason)
      : Error(path + ": " + what + " (" + os_reason + ")") {}
};

}  // namespace bbm

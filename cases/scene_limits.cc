#include "cases/scene_limits.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "cases/errors.h"
#include "cases/scene.h"

namespace bbm {

namespace {

// Where the scan stands: a string or comment is skipped whole; outside them the scan is either
// reading a key (line start, a table header, after '{' or ',' in an inline table) or a value.
class Scanner {
 public:
  Scanner(const std::string& text, const std::string& file) : t_(text), file_(file) {}

  void run() {
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (c == '\n') {
        ++line_;
        if (stack_.empty()) start_key();
        ++i_;
      } else if (c == '#') {
        while (i_ < t_.size() && t_[i_] != '\n') ++i_;
      } else if (c == '"' || c == '\'') {
        skip_string(c);
      } else {
        key_ ? key_char(c) : value_char(c);
        ++i_;
      }
    }
  }

 private:
  enum class Open { array, table };

  [[noreturn]] void fail(const std::string& why) const {
    throw InputError(file_ + ":" + std::to_string(line_), "", why);
  }
  void start_key() {
    key_ = true;
    parts_ = 1;
  }
  void open(Open o) {
    stack_.push_back(o);
    if (static_cast<int>(stack_.size()) > kMaxValueNesting)
      fail("arrays and inline tables nest deeper than " + std::to_string(kMaxValueNesting) +
           " levels (the limit of a scene file)");
  }
  void key_char(char c) {
    if (c == '.') {
      if (++parts_ > kMaxKeyParts)
        fail("a key or table header has more than " + std::to_string(kMaxKeyParts) +
             " dotted parts (the limit of a scene file)");
    } else if (c == '=') {
      key_ = false;
    } else if (c == ']') {
      parts_ = 1;  // the end of a table header
    } else if (c == '}' && !stack_.empty() && stack_.back() == Open::table) {
      stack_.pop_back();  // an empty inline table
      key_ = false;
    }
  }
  void value_char(char c) {
    if (c == '[') {
      open(Open::array);
    } else if (c == '{') {
      open(Open::table);
      start_key();
    } else if (c == ']' || c == '}') {
      if (!stack_.empty()) stack_.pop_back();
    } else if (c == ',' && !stack_.empty() && stack_.back() == Open::table) {
      start_key();
    }
  }
  // A basic ("...", with escapes) or literal ('...') string, single- or multi-line.
  void skip_string(char q) {
    const bool multi = t_.compare(i_, 3, std::string(3, q)) == 0;
    i_ += multi ? 3 : 1;
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (q == '"' && c == '\\') {
        i_ += 2;
        continue;
      }
      if (c == '\n') {
        if (!multi) return;  // unterminated: the parser says so
        ++line_;
      }
      if (c == q && (!multi || t_.compare(i_, 3, std::string(3, q)) == 0)) {
        i_ += multi ? 3 : 1;
        return;
      }
      ++i_;
    }
  }

  const std::string& t_;
  const std::string& file_;
  std::size_t i_ = 0;
  int line_ = 1;
  bool key_ = true;
  int parts_ = 1;
  std::vector<Open> stack_;
};

}  // namespace

void check_scene_text(const std::string& text, const std::string& file) {
  if (text.size() > kMaxSceneBytes)
    throw InputError(file, "",
                     "the scene file is larger than " + std::to_string(kMaxSceneBytes) +
                         " bytes (1 MiB, the limit of a scene file)");
  Scanner(text, file).run();
}

void check_override_key(const std::string& key) {
  int parts = 1;
  for (char c : key)
    if (c == '.' && ++parts > kMaxKeyParts)
      throw InputError("--set", key.substr(0, 60) + "...",
                       "more than " + std::to_string(kMaxKeyParts) + " dotted parts");
}

std::string scene_name_problem(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxSceneNameLength)
    return "is " + std::to_string(name.size()) + " characters long, more than " +
           std::to_string(kMaxSceneNameLength);
  if (name.front() == '.') return "starts with '.'";
  for (unsigned char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) {
      std::string shown = c >= 0x20 && c < 0x7f ? std::string("'") + char(c) + "'"
                                                 : "byte " + std::to_string(int(c));
      return "holds " + shown;
    }
  }
  return "";
}

std::string quoted(const std::string& text) {
  std::string q = "\"";
  for (unsigned char c : text) {
    if (c == '\n') q += "\\n";
    else if (c == '"' || c == '\\') q += std::string("\\") + char(c);
    else if (c < 0x20 || c == 0x7f) {
      const char* hex = "0123456789abcdef";
      q += std::string("\\x") + hex[c >> 4] + hex[c & 15];
    } else q += char(c);
  }
  return q + "\"";
}

void check_magnitudes(const Scene& s,
                      const std::function<void(const std::string&, const std::string&)>& fail) {
  const double L = std::max(s.geometry.width, s.geometry.height);
  const auto check = [&](const std::string& key, const char* what, double v) {
    if (std::abs(v) <= kMaxScale && (v == 0 || std::abs(v) >= kMinScale)) return;
    std::ostringstream m;
    m << what << " = " << std::abs(v) << " is outside [1e-100, 1e100]: the solvers' products of "
      << "it (and their squares, in norms and energies) would leave double precision's range";
    fail(key, m.str());
  };
  if (s.material.stiffness)
    for (double c : *s.material.stiffness)
      check("material.stiffness", "a stiffness constant x thickness [N/m]", c * s.geometry.thickness);
  else
    check("material.young", "E x thickness [N/m]", s.material.young * s.geometry.thickness);
  for (Edge e : kAllEdges) {
    const EdgeLoad& l = s.load(e);
    if (!l.present) continue;
    const std::string key = std::string("loads.") + edge_name(e);
    check(key, "the edge's load [N]", std::hypot(l.line_load.x, l.line_load.y) * s.geometry.edge_length(e));
  }
  for (size_t k = 0; k < s.patches.size(); ++k)
    check("loads.patch[" + std::to_string(k) + "]", "the patch's load [N]",
          std::hypot(s.patches[k].line_load.x, s.patches[k].line_load.y) * s.patches[k].width);
  check("geometry", "the body's longest side [m]", L);
}

}  // namespace bbm

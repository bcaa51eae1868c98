// Reading a scene's TOML: where errors point (Context), a table reader that records the keys it
// used so that whatever is left over is an unknown key (TableReader), and --set overrides.
// Internal to the scene's loading (cases/scene*.cc, cases/supports.cc; it includes toml++); not
// part of the scene's interface.
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <algorithm>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#define TOML_ENABLE_FORMATTERS 0
#include <toml++/toml.h>

#include "cases/nearest.h"
#include "cases/scene.h"

namespace bbm::scene_detail {

inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

inline const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

// Where errors point: the scene file (and line), or "--set" for a key given on the command line.
struct Context {
  std::string file;
  std::set<std::string> overridden;  // dotted keys set with --set

  [[noreturn]] void fail(const std::string& key, const std::string& reason,
                         const toml::node* where = nullptr) const {
    for (const std::string& k : overridden) {
      // The key itself, or a table above it, came from --set.
      if (key == k || key.rfind(k + ".", 0) == 0) throw InputError("--set", key, reason);
    }
    std::string f = file;
    if (where && where->source().begin.line > 0)
      f += ":" + std::to_string(where->source().begin.line);
    throw InputError(f, key, reason);
  }
};

class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, const Context& ctx)
      : t_(t), prefix_(std::move(prefix)), ctx_(ctx) {}

  std::string full(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& reason,
                         const toml::node* where = nullptr) const {
    // A required key missing beside an unknown one that is a typo of it: say both
    // ("material.young: missing ...; the table has youngs: did you mean young?").
    if (reason.rfind("missing", 0) == 0 && !t_.contains(key)) {
      for (auto&& [k, v] : t_) {
        const std::string other(k.str());
        if (!used_.count(other) && other != key &&
            nearest_name(other, std::set<std::string>{key}) == key)
          ctx_.fail(full(key), reason + "; the table has " + other + ", an unknown key: did you "
                                            "mean " + key + "?", &v);
      }
    }
    ctx_.fail(full(key), reason, where ? where : t_.get(key));
  }

  const toml::node* get(const std::string& key) {
    used_.insert(key);
    return t_.get(key);
  }
  bool has(const std::string& key) const { return t_.contains(key); }

  const toml::table& table(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) fail(key, "missing (a [" + full(key) + "] table is required)");
    if (!n->is_table()) fail(key, std::string("expected a table, got ") + type_name(*n), n);
    return *n->as_table();
  }
  const toml::table* optional_table(const std::string& key) {
    if (!has(key)) return nullptr;
    return &table(key);
  }

  // A finite number (TOML integer or float) that satisfies `ok`; `rule` says what ok means.
  double number(const std::string& key, std::optional<double> fallback,
                const std::function<bool(double)>& ok = nullptr, const std::string& rule = "") {
    const toml::node* n = get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "missing (required number)");
    }
    return number_of(key, *n, ok, rule);
  }
  double number_of(const std::string& key, const toml::node& n,
                   const std::function<bool(double)>& ok, const std::string& rule) const {
    if (!n.is_number()) fail(key, std::string("expected a number, got ") + type_name(n), &n);
    // toml++ will not hand out a large integer (beyond 2^53) as a double; convert it here.
    const double v = n.is_integer() ? static_cast<double>(n.value<int64_t>().value())
                                    : n.value<double>().value();
    if (!std::isfinite(v)) fail(key, "must be a finite number (got " + fmt(v) + ")", &n);
    if (ok && !ok(v)) fail(key, "must be " + rule + " (got " + fmt(v) + ")", &n);
    return v;
  }
  std::optional<double> optional_number(const std::string& key,
                                        const std::function<bool(double)>& ok = nullptr,
                                        const std::string& rule = "") {
    if (!has(key)) return std::nullopt;
    return number(key, std::nullopt, ok, rule);
  }
  long integer(const std::string& key, long fallback, long lo, long hi) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    if (!n->is_integer()) fail(key, std::string("expected an integer, got ") + type_name(*n), n);
    const long v = static_cast<long>(n->value<int64_t>().value());
    if (v < lo || v > hi)
      fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                    std::to_string(v) + ")",
           n);
    return v;
  }
  std::string string(const std::string& key, std::optional<std::string> fallback) {
    const toml::node* n = get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "missing (required string)");
    }
    if (!n->is_string()) fail(key, std::string("expected a string, got ") + type_name(*n), n);
    return n->value<std::string>().value();
  }
  // A string that must be one of `names`; returns its index.
  template <typename Enum>
  Enum choice(const std::string& key, std::optional<Enum> fallback,
              const std::vector<std::pair<const char*, Enum>>& names) {
    if (!has(key) && fallback) {
      get(key);
      return *fallback;
    }
    const std::string s = string(key, std::nullopt);
    std::string list;
    for (const auto& [name, value] : names) {
      if (s == name) return value;
      list += (list.empty() ? "" : ", ") + std::string(name);
    }
    fail(key, "unknown value \"" + s + "\" (expected one of: " + list + ")");
  }
  std::vector<double> numbers(const std::string& key, const toml::node& n, size_t exact_size,
                              const std::function<bool(double)>& ok, const std::string& rule) {
    const toml::array* a = n.as_array();
    if (!a) fail(key, std::string("expected an array of numbers, got ") + type_name(n), &n);
    if (exact_size && a->size() != exact_size)
      fail(key, "expected " + std::to_string(exact_size) + " numbers, got " +
                    std::to_string(a->size()),
           &n);
    if (a->empty()) fail(key, "must not be empty", &n);
    std::vector<double> out;
    for (const toml::node& e : *a) out.push_back(number_of(key, e, ok, rule));
    return out;
  }
  bool boolean(const std::string& key, bool fallback) {
    const toml::node* n = get(key);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(key, std::string("expected true or false, got ") + type_name(*n), n);
    return n->value<bool>().value();
  }
  std::vector<std::string> strings(const std::string& key) {
    const toml::node* n = get(key);
    const toml::array* a = n ? n->as_array() : nullptr;
    if (!a) fail(key, "expected an array of strings", n);
    if (a->empty()) fail(key, "must not be empty", n);
    std::vector<std::string> out;
    for (const toml::node& e : *a) {
      if (!e.is_string()) fail(key, std::string("expected strings, got ") + type_name(e), &e);
      out.push_back(e.value<std::string>().value());
    }
    return out;
  }
  Vec2 vec2(const std::string& key) {
    const toml::node* n = get(key);
    const std::vector<double> v = numbers(key, *n, 2, nullptr, "");
    return {v[0], v[1]};
  }

  // Everything in the table that nobody asked for is an unknown key.
  void finish() const {
    for (auto&& [k, v] : t_) {
      const std::string key(k.str());
      if (used_.count(key)) continue;
      const std::string near = nearest_name(key, used_);
      ctx_.fail(full(key), "unknown key" + (near.empty() ? std::string() : "; did you mean " + near + "?"),
                &v);
    }
  }

 private:
  const toml::table& t_;
  std::string prefix_;
  const Context& ctx_;
  std::set<std::string> used_;
};

const auto positive = [](double v) { return v > 0.0; };

// Apply one --set override to the parsed document.
inline void apply_override(toml::table& doc, const Override& o) {
  std::vector<std::string> parts;
  std::stringstream ss(o.key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw InputError("--set", o.key, "empty component in dotted key");
    parts.push_back(p);
  }
  if (parts.empty()) throw InputError("--set", o.key, "empty key");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + o.value);
  } catch (const toml::parse_error&) {
    // A bare word (hexagonal, explicit) is taken as a string; anything else is malformed.
    const bool bare = !o.value.empty() &&
                      o.value.find_first_of("\"'[]{}=,# \t") == std::string::npos;
    if (!bare) throw InputError("--set", o.key, "cannot parse value \"" + o.value + "\"");
    parsed.insert_or_assign("v", o.value);
  }
  toml::table* t = &doc;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw InputError("--set", o.key, parts[i] + " is not a table");
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), *parsed.get("v"));
}

}  // namespace bbm::scene_detail

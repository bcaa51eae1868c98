// libFuzzer target: scene loading, validation and --set parsing.
//
// Input: leading lines "--set key=value" are overrides, the rest is the scene's TOML. Every
// input must either parse into a Scene or raise bbm::InputError; anything else (another
// exception, a crash, a sanitizer report) is a bug. Build and run with `make fuzz`.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cases/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<bbm::Override> sets;
  const std::string prefix = "--set ";
  while (text.rfind(prefix, 0) == 0) {
    const size_t eol = text.find('\n');
    const std::string line = text.substr(prefix.size(), eol == std::string::npos
                                                            ? std::string::npos
                                                            : eol - prefix.size());
    try {
      sets.push_back(bbm::parse_override(line));
    } catch (const bbm::InputError&) {
    }
    text = eol == std::string::npos ? std::string() : text.substr(eol + 1);
  }
  try {
    const bbm::Scene s = bbm::parse_scene(text, "fuzz.toml", sets);
    // A scene that loads is fully validated: these must hold.
    if (!(s.geometry.width > 0) || !(s.material.young > 0) || s.dem.lambdas.empty() ||
        !(s.material.poisson > -1 && s.material.poisson < 0.5))
      __builtin_trap();
  } catch (const bbm::InputError&) {
  }
  return 0;
}

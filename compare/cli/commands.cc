// The subcommands' shared option parsing; each subcommand has its own file in compare/cli/.
#include "compare/cli/commands.h"

#include <cmath>
#include <sstream>

#include "cases/errors.h"
#include "compare/report/paths.h"

namespace bbm::compare {

std::vector<double> parse_lambda_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v) || !(v > 0.0) || v > 2.0)
      throw InputError("command line", "--lambdas",
                       "\"" + item + "\" is not a number in (0, 2]");
    out.push_back(v);
  }
  if (out.size() < 2) throw InputError("command line", "--lambdas", "give two or more values");
  return out;
}

std::string fem_cache_dir_of(bool on, const std::string& dir) {
  if (!on) return "";
  return dir.empty() ? default_fem_cache_dir() : dir;
}

}  // namespace bbm::compare

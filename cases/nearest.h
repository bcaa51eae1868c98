// The name a typo most likely meant, for messages ("did you mean young?").
#pragma once

#include <algorithm>
#include <set>
#include <string>
#include <vector>

namespace bbm {

// Levenshtein distance: how many one-letter edits turn a into b (keys are short).
inline size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The one of `names` a typo of `key` most likely meant: within two edits (or a third of the
// key's length), the nearest; "" when none is that near.
inline std::string nearest_name(const std::string& key, const std::set<std::string>& names) {
  std::string best;
  size_t best_d = std::max<size_t>(2, key.size() / 3) + 1;
  for (const std::string& n : names) {
    const size_t d = edit_distance(key, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  return best;
}

}  // namespace bbm

#include "core/suggest.h"

#include <algorithm>
#include <numeric>

namespace rolab {

std::size_t editDistance(std::string_view a, std::string_view b) {
  // One rolling row is enough: each cell only needs its left, upper and upper-left neighbours.
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t upper = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = upper;
    }
  }
  return row[b.size()];
}

std::optional<std::string> closestMatch(std::string_view typed,
                                        const std::vector<std::string>& candidates) {
  const std::size_t limit = std::max<std::size_t>(2, typed.size() / 3);
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t d = editDistance(typed, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best;
}

std::string unknownMessage(std::string_view what, std::string_view typed,
                           const std::vector<std::string>& candidates,
                           std::string_view list_name) {
  std::string message = std::string(what) + " '" + std::string(typed) + "'; ";
  if (const auto match = closestMatch(typed, candidates)) return message + "did you mean '" + *match + "'?";
  message += std::string(list_name) + ":";
  for (std::size_t i = 0; i < candidates.size(); ++i) message += (i ? ", " : " ") + candidates[i];
  return message;
}

std::string unknownKeyMessage(std::string_view typed, const std::vector<std::string>& candidates) {
  return unknownMessage("unknown key", typed, candidates, "valid keys are");
}

}  // namespace rolab

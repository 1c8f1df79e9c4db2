#include "estimator/options.h"

#include <array>
#include <utility>

namespace rolab {
namespace {

// The one spelling of each robust loss (the scenario key slam.map_robust_loss uses it too).
constexpr std::array<std::pair<std::string_view, RobustLoss>, 4> kRobustLossNames{{
    {"none", RobustLoss::kNone},
    {"huber", RobustLoss::kHuber},
    {"cauchy", RobustLoss::kCauchy},
    {"mixture", RobustLoss::kMixture},
}};

}  // namespace

bool parseRobustLoss(std::string_view name, RobustLoss* out) {
  for (const auto& [spelled, loss] : kRobustLossNames) {
    if (spelled == name) {
      *out = loss;
      return true;
    }
  }
  return false;
}

std::string_view toString(RobustLoss loss) {
  for (const auto& [spelled, value] : kRobustLossNames) {
    if (value == loss) return spelled;
  }
  return "none";
}

const std::vector<std::string>& robustLossNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& [spelled, loss] : kRobustLossNames) out.emplace_back(spelled);
    return out;
  }();
  return names;
}

}  // namespace rolab

#include "estimator/registry.h"

#include <stdexcept>

#include "estimator/ekf_localization.h"

namespace rolab {

const std::vector<std::string>& estimatorNames() {
  static const std::vector<std::string> names{"ekf-loc"};
  return names;
}

std::unique_ptr<Estimator> makeEstimator(const EstimatorSpec& spec) {
  const std::string label = spec.label.empty() ? spec.name : spec.label;
  if (spec.name == "ekf-loc") return std::make_unique<EkfLocalization>(spec.ekf, label);
  throw std::invalid_argument("unknown estimator '" + spec.name + "'");
}

}  // namespace rolab

// The scenario loader's list of estimator names and the registry's must agree: the loader
// validates names before any estimator is built, the registry builds them.
#include <gtest/gtest.h>

#include "estimator/registry.h"
#include "scenarios/loader.h"

namespace rolab {
namespace {

TEST(Registry, LoaderAcceptsExactlyTheNamesTheRegistryBuilds) {
  EXPECT_EQ(scenarios::knownEstimatorNames(), estimatorNames());
  for (const std::string& name : estimatorNames()) {
    EstimatorSpec spec;
    spec.name = name;
    EXPECT_NE(makeEstimator(spec), nullptr) << name;
  }
  EstimatorSpec bad;
  bad.name = "ekf-nope";
  EXPECT_THROW(makeEstimator(bad), std::invalid_argument);
}

}  // namespace
}  // namespace rolab

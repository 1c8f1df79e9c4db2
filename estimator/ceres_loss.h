#pragma once
/// @file ceres_loss.h
/// @brief Internal to estimator/*.cpp (includes Ceres): the ceres::LossFunction of each RobustLoss
/// of robust_loss.h, with a = the bend in whitened units. Ceres' loss argument is s = r² and its
/// cost ½ρ(s), so these are exactly robust_loss.h's ρ.
#include <algorithm>

#include <ceres/loss_function.h>

#include "estimator/robust_loss.h"

namespace rolab::detail {

/// ρ(s) = min(s, a²). ρ' = 0 beyond a² (Ceres' corrector then drops the term, as for Tukey's loss).
class MixtureLoss final : public ceres::LossFunction {
 public:
  explicit MixtureLoss(double a) : a2_(a * a) {}
  void Evaluate(double s, double rho[3]) const override {
    if (s <= a2_) {
      rho[0] = s;
      rho[1] = 1.0;
    } else {
      rho[0] = a2_;
      rho[1] = 0.0;
    }
    rho[2] = 0.0;
  }

 private:
  double a2_;
};

/// Owned by the caller (or by the ceres::Problem it is given to); nullptr for "none".
inline ceres::LossFunction* makeCeresLoss(RobustLoss loss, double a) {
  switch (loss) {
    case RobustLoss::kNone: return nullptr;
    case RobustLoss::kHuber: return new ceres::HuberLoss(a);
    case RobustLoss::kCauchy: return new ceres::CauchyLoss(a);
    case RobustLoss::kMixture: return new MixtureLoss(a);
  }
  return nullptr;
}

}  // namespace rolab::detail

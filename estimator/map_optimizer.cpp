#include "estimator/map_optimizer.h"

#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "estimator/ceres_loss.h"
#include "estimator/range_model.h"
#include "estimator/robust_loss.h"

namespace rolab {
namespace {

/// Eigenvalue ratio below which P counts as near singular (see the header).
constexpr double kMinEigenRatio = 1e-10;

using Loss = RobustLoss;

/// Everything both the direct cost and the Ceres problem need, checked once.
struct Prepared {
  bool ok = false;
  std::string message;
  Eigen::Index n = 0;  // beacons
  Loss loss = Loss::kNone;
  double loss_a = 1.0;  // Ceres' loss scale, in whitened units (robust_scale_m / σ_b)
  struct Term {
    Eigen::Index a = 0;
    Eigen::Index b = 0;
    double corrected_m = 0.0;
  };
  std::vector<Term> terms;
  int skipped = 0;
  double jitter = 0.0;
  Eigen::LLT<MatX> llt;  // of P' = sym(P) + δI
  MatX whiten;           // L⁻¹, so ‖L⁻¹ d‖² = dᵀ P'⁻¹ d
};

Prepared prepare(const std::vector<BeaconId>& ids, const VecX& q_hat, const MatX& P,
                 const std::vector<BeaconToBeaconRange>& ranges, const MapOptimizerOptions& options) {
  Prepared prep;
  if (!options.validate(&prep.message)) return prep;
  prep.loss = options.robust_loss;
  prep.loss_a = options.robust_scale_m / options.sigma_b_m;
  prep.n = static_cast<Eigen::Index>(ids.size());
  const Eigen::Index dim = 2 * prep.n;
  if (q_hat.size() != dim || P.rows() != dim || P.cols() != dim) {
    prep.message = "q_hat must have 2 entries and P 2x2 entries per beacon";
    return prep;
  }
  if (!q_hat.allFinite() || !P.allFinite()) {
    prep.message = "q_hat and P must be finite";
    return prep;
  }
  std::unordered_map<BeaconId, Eigen::Index> index;
  for (Eigen::Index k = 0; k < prep.n; ++k) {
    if (!index.emplace(ids[static_cast<std::size_t>(k)], k).second) {
      prep.message = "beacon id " + std::to_string(ids[static_cast<std::size_t>(k)].value) + " appears twice";
      return prep;
    }
  }
  for (const BeaconToBeaconRange& r : ranges) {
    const auto ia = index.find(r.a);
    const auto ib = index.find(r.b);
    if (ia == index.end() || ib == index.end() || r.a == r.b || !std::isfinite(r.range_m)) {
      ++prep.skipped;
      continue;
    }
    prep.terms.push_back({ia->second, ib->second, RangeModel::corrected(r.range_m, options.calibration)});
  }
  if (prep.n == 0) {
    prep.ok = true;
    return prep;
  }

  // An EKF covariance can come out a hair asymmetric or indefinite after many updates; symmetrize,
  // and lift the spectrum just enough that the Cholesky factor and its inverse stay well scaled.
  const MatX S = 0.5 * (P + P.transpose());
  const Eigen::SelfAdjointEigenSolver<MatX> es(S, Eigen::EigenvaluesOnly);
  const double lambda_min = es.eigenvalues()(0);
  const double lambda_max = es.eigenvalues()(dim - 1);
  if (!(lambda_max > 0.0)) {
    prep.message = "P has no positive eigenvalue";
    return prep;
  }
  if (lambda_min < kMinEigenRatio * lambda_max) prep.jitter = kMinEigenRatio * lambda_max - lambda_min;
  const MatX P_reg = S + prep.jitter * MatX::Identity(dim, dim);
  prep.llt.compute(P_reg);
  if (prep.llt.info() != Eigen::Success) {
    prep.message = "Cholesky of P failed";
    return prep;
  }
  prep.whiten = prep.llt.matrixL().solve(MatX::Identity(dim, dim));
  prep.ok = true;
  return prep;
}

/// The prior ½‖L⁻¹(q − q̂)‖² over all beacon blocks at once: linear, so its Jacobian is L⁻¹ itself
/// and autodiff would only add cost.
class WhitenedPrior final : public ceres::CostFunction {
 public:
  WhitenedPrior(const MatX& whiten, const VecX& q_hat) : whiten_(whiten), q_hat_(q_hat) {
    set_num_residuals(static_cast<int>(q_hat_.size()));
    for (Eigen::Index k = 0; k < q_hat_.size() / 2; ++k) mutable_parameter_block_sizes()->push_back(2);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Index dim = q_hat_.size();
    VecX d(dim);
    for (Eigen::Index k = 0; k < dim / 2; ++k) {
      d(2 * k) = parameters[k][0] - q_hat_(2 * k);
      d(2 * k + 1) = parameters[k][1] - q_hat_(2 * k + 1);
    }
    Eigen::Map<VecX>(residuals, dim) = whiten_ * d;
    if (jacobians != nullptr) {
      using RowMajorX2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
      for (Eigen::Index k = 0; k < dim / 2; ++k) {
        if (jacobians[k] != nullptr) Eigen::Map<RowMajorX2>(jacobians[k], dim, 2) = whiten_.middleCols(2 * k, 2);
      }
    }
    return true;
  }

 private:
  MatX whiten_;
  VecX q_hat_;
};

/// The problem optimizeBeaconMap solves, over the parameter blocks q.data() + 2k (q must outlive it).
void buildProblem(const Prepared& prep, const VecX& q_hat, const MapOptimizerOptions& options, VecX& q,
                  ceres::Problem& problem, std::vector<double*>& blocks) {
  blocks.clear();
  for (Eigen::Index k = 0; k < prep.n; ++k) {
    blocks.push_back(q.data() + 2 * k);
    problem.AddParameterBlock(blocks.back(), 2);
  }
  problem.AddResidualBlock(new WhitenedPrior(prep.whiten, q_hat), nullptr, blocks);
  for (const Prepared::Term& t : prep.terms) {
    // (c(r) − ‖q_a − q_b‖) / σ_b, written as k·(‖q_a − q_b‖ − c(r)) with k = −1/σ_b: the same bits.
    auto* cost = new ceres::AutoDiffCostFunction<RangeModel::CostResidual, 1, 2, 2>(
        new RangeModel::CostResidual{t.corrected_m, -(1.0 / options.sigma_b_m)});
    problem.AddResidualBlock(cost, detail::makeCeresLoss(prep.loss, prep.loss_a), blocks[static_cast<std::size_t>(t.a)],
                             blocks[static_cast<std::size_t>(t.b)]);
  }
}

/// Ceres' Problem::Evaluate over the blocks in caller order (J = 2 × Ceres' cost).
bool evaluateProblem(ceres::Problem& problem, const std::vector<double*>& blocks, double* ceres_cost,
                     std::vector<double>* gradient, ceres::CRSMatrix* jacobian) {
  ceres::Problem::EvaluateOptions eval;
  eval.parameter_blocks = blocks;
  eval.num_threads = 1;
  return problem.Evaluate(eval, ceres_cost, nullptr, gradient, jacobian);
}

MatX gaussNewtonCovariance(const ceres::CRSMatrix& J, Eigen::Index dim) {
  MatX dense = MatX::Zero(J.num_rows, J.num_cols);
  for (int row = 0; row < J.num_rows; ++row) {
    for (int k = J.rows[static_cast<std::size_t>(row)]; k < J.rows[static_cast<std::size_t>(row) + 1]; ++k) {
      dense(row, J.cols[static_cast<std::size_t>(k)]) = J.values[static_cast<std::size_t>(k)];
    }
  }
  // The whitened prior alone makes JᵀJ ⪰ P'⁻¹ ≻ 0, so the Cholesky cannot fail for valid input.
  const MatX H = dense.transpose() * dense;
  const Eigen::LLT<MatX> llt(H);
  if (llt.info() != Eigen::Success) return MatX();
  MatX cov = llt.solve(MatX::Identity(dim, dim));
  return 0.5 * (cov + cov.transpose());
}

}  // namespace

bool MapOptimizerOptions::validate(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(sigma_b_m > 0.0) || !std::isfinite(sigma_b_m)) return fail("sigma_b_m must be > 0");
  if (!(calibration.scale > 0.0) || !std::isfinite(calibration.offset_m)) {
    return fail("calibration.scale must be > 0 and offset_m finite");
  }
  if (!(robust_scale_m > 0.0) || !std::isfinite(robust_scale_m)) return fail("robust_scale_m must be > 0");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(function_tolerance > 0.0) || !(gradient_tolerance > 0.0) || !(parameter_tolerance > 0.0)) {
    return fail("tolerances must be > 0");
  }
  return true;
}

double mapCost(const std::vector<BeaconId>& ids, const VecX& q_hat, const MatX& P,
               const std::vector<BeaconToBeaconRange>& ranges, const MapOptimizerOptions& options,
               const VecX& q, VecX* gradient) {
  const Prepared prep = prepare(ids, q_hat, P, ranges, options);
  if (!prep.ok || q.size() != q_hat.size()) return std::numeric_limits<double>::quiet_NaN();
  if (prep.n == 0) {
    if (gradient) gradient->resize(0);
    return 0.0;
  }
  const VecX d = q - q_hat;
  double J = d.dot(prep.llt.solve(d));
  const double inv_var = 1.0 / (options.sigma_b_m * options.sigma_b_m);
  for (const Prepared::Term& t : prep.terms) {
    const double e = t.corrected_m - (q.segment<2>(2 * t.b) - q.segment<2>(2 * t.a)).norm();
    J += robustRho(prep.loss, prep.loss_a, e * e * inv_var);
  }
  if (gradient) {
    VecX q_eval = q;
    ceres::Problem problem;
    std::vector<double*> blocks;
    buildProblem(prep, q_hat, options, q_eval, problem, blocks);
    double ceres_cost = 0.0;
    std::vector<double> g;
    if (!evaluateProblem(problem, blocks, &ceres_cost, &g, nullptr)) return std::numeric_limits<double>::quiet_NaN();
    *gradient = 2.0 * Eigen::Map<const VecX>(g.data(), static_cast<Eigen::Index>(g.size()));
  }
  return J;
}

MapOptimizerResult optimizeBeaconMap(const std::vector<BeaconId>& ids, const VecX& q_hat, const MatX& P,
                                     const std::vector<BeaconToBeaconRange>& ranges,
                                     const MapOptimizerOptions& options) {
  MapOptimizerResult result;
  result.ids = ids;
  result.q = q_hat;
  result.covariance = P;
  const Prepared prep = prepare(ids, q_hat, P, ranges, options);
  result.used_ranges = static_cast<int>(prep.terms.size());
  result.skipped_ranges = prep.skipped;
  result.prior_jitter = prep.jitter;
  if (!prep.ok) {
    result.message = prep.message;
    return result;
  }
  if (prep.n == 0) {
    result.ok = true;
    result.converged = true;
    result.message = "no beacons";
    return result;
  }

  VecX q = q_hat;
  ceres::Problem problem;
  std::vector<double*> blocks;
  buildProblem(prep, q_hat, options, q, problem, blocks);

  ceres::Solver::Options solver;
  // The whitened prior couples every beacon with every other: the normal equations are dense.
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.num_threads = 1;  // determinism: no thread-count-dependent summation order
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);

  result.message = summary.BriefReport();
  result.initial_cost = 2.0 * summary.initial_cost;
  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.final_cost = result.initial_cost;
  if (summary.termination_type != ceres::CONVERGENCE && summary.termination_type != ceres::NO_CONVERGENCE) {
    return result;  // q̂ and P stay in the result
  }
  result.ok = true;
  result.q = q;
  result.final_cost = 2.0 * summary.final_cost;
  result.covariance.resize(0, 0);
  if (options.compute_covariance) {
    double ceres_cost = 0.0;
    ceres::CRSMatrix J;
    if (evaluateProblem(problem, blocks, &ceres_cost, nullptr, &J)) result.covariance = gaussNewtonCovariance(J, 2 * prep.n);
  }
  return result;
}

}  // namespace rolab

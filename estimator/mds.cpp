#include "estimator/mds.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "core/align2d.h"
#include "core/assert.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool known(const MatX& W, Eigen::Index i, Eigen::Index j) { return i != j && W(i, j) > 0.0; }

bool squareSameSize(const MatX& D, const MatX& W) {
  return D.rows() == D.cols() && W.rows() == W.cols() && D.rows() == W.rows();
}

/// True when the graph of known distances has a single connected component.
bool isConnected(const MatX& W) {
  const Eigen::Index n = W.rows();
  if (n <= 1) return true;
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  std::vector<Eigen::Index> stack{0};
  seen[0] = 1;
  Eigen::Index count = 1;
  while (!stack.empty()) {
    const Eigen::Index i = stack.back();
    stack.pop_back();
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!seen[static_cast<std::size_t>(j)] && known(W, i, j)) {
        seen[static_cast<std::size_t>(j)] = 1;
        ++count;
        stack.push_back(j);
      }
    }
  }
  return count == n;
}

MatX subMatrix(const MatX& M, const std::vector<int>& idx) {
  const auto k = static_cast<Eigen::Index>(idx.size());
  MatX S(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) S(a, b) = M(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
  }
  return S;
}

// ----------------------------------------------------------------------- Bron–Kerbosch ----
// Sets are sorted vectors of node indices: n is small, and sorted vectors keep every step (and so
// the order in which cliques are found) deterministic.
using NodeSet = std::vector<int>;

class CliqueSearch {
 public:
  CliqueSearch(const MatX& W, int min_size) : n_(static_cast<int>(W.rows())), min_size_(min_size) {
    neighbours_.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) {
        if (known(W, i, j)) neighbours_[static_cast<std::size_t>(i)].push_back(j);
      }
    }
  }

  std::vector<NodeSet> run() {
    NodeSet all(static_cast<std::size_t>(n_));
    std::iota(all.begin(), all.end(), 0);
    NodeSet r;
    expand(r, all, NodeSet{});
    return std::move(found_);
  }

 private:
  NodeSet intersect(const NodeSet& s, int v) const {
    NodeSet out;
    const NodeSet& nb = neighbours_[static_cast<std::size_t>(v)];
    std::set_intersection(s.begin(), s.end(), nb.begin(), nb.end(), std::back_inserter(out));
    return out;
  }

  void expand(NodeSet& r, NodeSet p, NodeSet x) {
    if (p.empty() && x.empty()) {
      if (static_cast<int>(r.size()) >= min_size_) found_.push_back(r);
      return;
    }
    // Every clique found below contains r and only nodes of p.
    if (static_cast<int>(r.size() + p.size()) < min_size_) return;
    // Tomita pivot u ∈ p ∪ x with the most neighbours in p. A maximal clique extending r must hold
    // u or a non-neighbour of u (otherwise u could be added to it), so branching on p \ N(u) alone
    // still finds every one, and exactly once.
    int pivot = -1;
    std::size_t best = 0;
    for (const NodeSet* s : {&p, &x}) {
      for (int u : *s) {
        const std::size_t c = intersect(p, u).size();
        if (pivot < 0 || c > best) {
          pivot = u;
          best = c;
        }
      }
    }
    const NodeSet& pivot_nb = neighbours_[static_cast<std::size_t>(pivot)];
    NodeSet candidates;
    std::set_difference(p.begin(), p.end(), pivot_nb.begin(), pivot_nb.end(),
                        std::back_inserter(candidates));
    for (int v : candidates) {
      r.push_back(v);
      expand(r, intersect(p, v), intersect(x, v));
      r.pop_back();
      p.erase(std::lower_bound(p.begin(), p.end(), v));
      x.insert(std::lower_bound(x.begin(), x.end(), v), v);
    }
  }

  int n_;
  int min_size_;
  std::vector<NodeSet> neighbours_;
  std::vector<NodeSet> found_;
};

/// RMS distance of points (k×2) from their best-fitting line: the smaller singular value of the
/// centred points over √k.
double spreadAcrossBestLine(const MatX& P) {
  const MatX C = P.rowwise() - P.colwise().mean();
  const Eigen::SelfAdjointEigenSolver<Mat2> es(Mat2(C.transpose() * C));
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)) / static_cast<double>(P.rows()));
}

/// Levenberg–Marquardt on the stress from X (n×2, modified in place). The three gauge freedoms
/// (translation, rotation) make JᵀJ singular; LM's damping takes care of that, so nothing is fixed.
/// Returns the iterations used and whether Ceres reported convergence.
std::pair<int, bool> polishStress(const MatX& D, const MatX& W, int max_iterations, MatX& X) {
  const Eigen::Index n = D.rows();
  // Ceres wants each point as contiguous (x, y): work on a row-major copy.
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> P = X;
  ceres::Problem problem;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (!known(W, i, j)) continue;
      // √w · (‖x_i − x_j‖ − δ): one known distance, through the one range model.
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RangeModel::CostResidual, 1, 2, 2>(
                                   new RangeModel::CostResidual{D(i, j), std::sqrt(W(i, j))}),
                               nullptr, P.row(i).data(), P.row(j).data());
    }
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = max_iterations;
  // Exact data polish to rounding level; the stress is ½ Σ r² here, so these are tight on purpose.
  solver.function_tolerance = 1e-16;
  solver.gradient_tolerance = 1e-16;
  solver.parameter_tolerance = 1e-14;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  const bool usable = summary.termination_type == ceres::CONVERGENCE || summary.termination_type == ceres::NO_CONVERGENCE;
  if (usable) X = P;
  return {summary.num_successful_steps + summary.num_unsuccessful_steps,
          summary.termination_type == ceres::CONVERGENCE};
}

}  // namespace

bool SmacofOptions::validate(std::string* error) const {
  if (max_iterations >= 0 && relative_tolerance >= 0.0 && absolute_tolerance >= 0.0 && polish_iterations >= 0) {
    return true;
  }
  if (error) *error = "smacof: iterations and tolerances must be >= 0";
  return false;
}

// ------------------------------------------------------------------------- distance graph ----
DistanceMatrices buildDistanceMatrices(int n, const std::vector<NodeDistance>& distances) {
  DistanceMatrices out;
  const Eigen::Index m = std::max(n, 0);
  out.distance = MatX::Zero(m, m);
  out.weight = MatX::Zero(m, m);
  for (const NodeDistance& d : distances) {
    if (d.i == d.j || d.i < 0 || d.j < 0 || d.i >= n || d.j >= n || !std::isfinite(d.distance_m) ||
        d.distance_m < 0.0) {
      ++out.skipped;
      continue;
    }
    out.distance(d.i, d.j) += d.distance_m;
    out.weight(d.i, d.j) += 1.0;
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = i + 1; j < m; ++j) {
      // Measurements may name a pair in either order; pool both directions.
      const double w = out.weight(i, j) + out.weight(j, i);
      const double mean = w > 0.0 ? (out.distance(i, j) + out.distance(j, i)) / w : 0.0;
      out.distance(i, j) = out.distance(j, i) = mean;
      out.weight(i, j) = out.weight(j, i) = w;
    }
  }
  return out;
}

double mdsStress(const MatX& D, const MatX& W, const MatX& X) {
  ROLAB_ASSERT(squareSameSize(D, W) && X.rows() == D.rows() && X.cols() == 2, "sizes");
  double s = 0.0;
  for (Eigen::Index i = 0; i < D.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < D.rows(); ++j) {
      if (!known(W, i, j)) continue;  // D may hold anything (even NaN) where unknown
      const double e = (X.row(i) - X.row(j)).norm() - D(i, j);
      s += W(i, j) * e * e;
    }
  }
  return s;
}

// -------------------------------------------------------------------------- classical MDS ----
ClassicalMdsResult classicalMds(const MatX& D) {
  ROLAB_ASSERT(D.rows() == D.cols() && D.rows() >= 1, "D must be square, n >= 1");
  const Eigen::Index n = D.rows();
  ClassicalMdsResult out;
  // Double centring written out (B = −½ (S − row means − column means + grand mean)) instead of
  // forming J: same result, O(n²) instead of two O(n³) products.
  const MatX S = D.array().square().matrix();
  const VecX row_mean = S.rowwise().mean();
  const VecX col_mean = S.colwise().mean().transpose();
  const double grand = S.mean();
  MatX B(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) B(i, j) = -0.5 * (S(i, j) - row_mean(i) - col_mean(j) + grand);
  }
  B = 0.5 * (B + B.transpose());  // exact symmetry for the self-adjoint solver
  const Eigen::SelfAdjointEigenSolver<MatX> es(B);
  out.points = MatX::Zero(n, 2);
  for (int k = 0; k < 2 && k < n; ++k) {
    const Eigen::Index col = n - 1 - k;  // eigenvalues come in increasing order
    const double lambda = es.eigenvalues()(col);
    out.eigenvalues(k) = lambda;
    VecX v = es.eigenvectors().col(col);
    Eigen::Index arg = 0;
    v.cwiseAbs().maxCoeff(&arg);
    if (v(arg) < 0.0) v = -v;
    out.points.col(k) = v * std::sqrt(std::max(lambda, 0.0));
  }
  out.stress = mdsStress(D, MatX::Ones(n, n), out.points);
  return out;
}

// ------------------------------------------------------------------------ missing entries ----
MatX shortestPathCompletion(const MatX& D, const MatX& W) {
  ROLAB_ASSERT(squareSameSize(D, W), "D and W must be square and of one size");
  const Eigen::Index n = D.rows();
  MatX G = MatX::Constant(n, n, kInf);
  for (Eigen::Index i = 0; i < n; ++i) {
    G(i, i) = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (known(W, i, j)) G(i, j) = D(i, j);
    }
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (G(i, k) == kInf) continue;
      for (Eigen::Index j = 0; j < n; ++j) {
        // Known entries may be lowered too: a measured distance longer than a path of other
        // measurements is inconsistent, and the shorter value is the safer start.
        G(i, j) = std::min(G(i, j), G(i, k) + G(k, j));
      }
    }
  }
  return G;
}

SmacofResult smacof(const MatX& D, const MatX& W, const MatX& X0, const SmacofOptions& options) {
  SmacofResult out;
  out.points = X0;
  if (!squareSameSize(D, W) || X0.rows() != D.rows() || X0.cols() != 2) {
    out.message = "smacof: D, W must be n x n and X0 n x 2";
    return out;
  }
  if (!options.validate(&out.message)) return out;
  const Eigen::Index n = D.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      if (!(W(i, j) >= 0.0) || W(i, j) != W(j, i) || (W(i, j) > 0.0 && (!std::isfinite(D(i, j)) || D(i, j) < 0.0 || D(i, j) != D(j, i)))) {
        out.message = "smacof: W must be symmetric, >= 0, and D symmetric, finite and >= 0 where W > 0";
        return out;
      }
    }
  }
  if (!X0.allFinite()) {
    out.message = "smacof: X0 is not finite";
    return out;
  }
  if (!isConnected(W)) {
    out.message = "smacof: the graph of known distances is not connected";
    return out;
  }

  // Weighted Laplacian V; for a connected graph its null space is span(1), so
  // V⁺ = (V + 11ᵀ/n)⁻¹ − 11ᵀ/n, and V + 11ᵀ/n is positive definite.
  MatX V = MatX::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!known(W, i, j)) continue;
      V(i, j) = -W(i, j);
      V(i, i) += W(i, j);
    }
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  const MatX ones = MatX::Constant(n, n, inv_n);
  const Eigen::LLT<MatX> llt(V + ones);
  if (llt.info() != Eigen::Success) {
    out.message = "smacof: weighted Laplacian is singular";
    return out;
  }
  const MatX V_pinv = llt.solve(MatX::Identity(n, n)) - ones;

  // The Guttman transform maps any X onto centred configurations; start centred as well so the
  // returned points are always centred, whatever the iteration count.
  MatX X = X0.rowwise() - X0.colwise().mean();
  double sigma = mdsStress(D, W, X);
  out.initial_stress = sigma;
  if (options.record_history) out.stress_history.push_back(sigma);
  MatX B(n, n);
  for (int it = 0; it < options.max_iterations; ++it) {
    if (sigma <= options.absolute_tolerance) {
      out.converged = true;
      break;
    }
    B.setZero();
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!known(W, i, j)) continue;
        const double d = (X.row(i) - X.row(j)).norm();
        // At d = 0 the majorizer's subgradient choice is 0 (de Leeuw), which keeps the bound.
        if (d > 0.0) B(i, j) = -W(i, j) * D(i, j) / d;
      }
      B(i, i) = -B.row(i).sum();
    }
    const MatX X_next = V_pinv * (B * X);
    const double sigma_next = mdsStress(D, W, X_next);
    ++out.iterations;
    const double decrease = sigma - sigma_next;
    X = X_next;
    if (options.record_history) out.stress_history.push_back(sigma_next);
    sigma = sigma_next;
    if (decrease <= options.relative_tolerance * (sigma + decrease) || sigma <= options.absolute_tolerance) {
      out.converged = true;
      break;
    }
  }
  if (options.polish_iterations > 0 && sigma > options.absolute_tolerance) {
    MatX X_polished = X;
    const auto [polish_iterations, polish_converged] = polishStress(D, W, options.polish_iterations, X_polished);
    X_polished = X_polished.rowwise() - X_polished.colwise().mean();
    const double sigma_polished = mdsStress(D, W, X_polished);
    // LM is monotone in its own cost (= σ/2), so this only guards against a failed solve.
    if (sigma_polished <= sigma) {
      X = X_polished;
      sigma = sigma_polished;
      out.polished = true;
      out.polish_iterations = polish_iterations;
      out.converged = out.converged || polish_converged;
    }
  }
  out.ok = true;
  out.points = X;
  out.stress = sigma;
  out.message = std::string(out.converged ? "converged" : "max_iterations reached") + " after " +
                std::to_string(out.iterations) + " SMACOF + " + std::to_string(out.polish_iterations) +
                " polish iterations";
  return out;
}

SmacofResult mdsWithMissing(const MatX& D, const MatX& W, const SmacofOptions& options) {
  if (!squareSameSize(D, W) || D.rows() < 1) {
    SmacofResult out;
    out.message = "mdsWithMissing: D and W must be n x n, n >= 1";
    return out;
  }
  const MatX G = shortestPathCompletion(D, W);
  if (!G.allFinite()) {
    SmacofResult out;
    out.points = MatX::Constant(D.rows(), 2, kNaN);
    out.message = "mdsWithMissing: the graph of known distances is not connected";
    return out;
  }
  return smacof(D, W, classicalMds(G).points, options);
}

// -------------------------------------------------------------------------------- cliques ----
std::vector<std::vector<int>> findMaximalCliques(const MatX& W, int min_size) {
  ROLAB_ASSERT(W.rows() == W.cols(), "W must be square");
  std::vector<NodeSet> cliques = CliqueSearch(W, std::max(min_size, 1)).run();
  for (NodeSet& c : cliques) std::sort(c.begin(), c.end());
  std::sort(cliques.begin(), cliques.end(), [](const NodeSet& a, const NodeSet& b) {
    return a.size() != b.size() ? a.size() > b.size() : a < b;
  });
  return cliques;
}

// ------------------------------------------------------------------------------- patching ----
bool PatchOptions::validate(std::string* error) const {
  auto fail = [error](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (min_clique_size < 3) return fail("min_clique_size must be >= 3");
  if (min_shared < (allow_reflection ? 3 : 2)) return fail("min_shared must be >= 3 with reflections (>= 2 without)");
  if (!(min_shared_spread_m >= 0.0)) return fail("min_shared_spread_m must be >= 0");
  if (!(max_fit_rms_m > 0.0)) return fail("max_fit_rms_m must be > 0");
  return smacof.validate(error);
}

PatchResult patchCliqueMaps(const MatX& D, const MatX& W, const PatchOptions& options) {
  PatchResult out;
  if (!options.validate(&out.message)) return out;
  if (!squareSameSize(D, W)) {
    out.message = "D and W must be n x n";
    return out;
  }
  const Eigen::Index n = D.rows();
  out.points = MatX::Constant(n, 2, kNaN);
  out.cliques = findMaximalCliques(W, options.min_clique_size);
  if (out.cliques.empty()) {
    for (int i = 0; i < n; ++i) out.left_out.push_back(i);
    out.message = "no clique of min_clique_size nodes";
    return out;
  }

  // Running sums of each node's transformed positions: a node in several cliques ends at the mean.
  MatX sum = MatX::Zero(n, 2);
  VecX count = VecX::Zero(n);
  auto mapPosition = [&](int i) -> Vec2 { return sum.row(i).transpose() / count(i); };

  std::vector<MatX> sub_maps;
  sub_maps.reserve(out.cliques.size());
  for (const NodeSet& c : out.cliques) sub_maps.push_back(classicalMds(subMatrix(D, c)).points);

  std::vector<char> merged(out.cliques.size(), 0);
  auto addToMap = [&](std::size_t k, const Rigid2d& T) {
    const MatX P = applyRigid2d(T, sub_maps[k]);
    for (std::size_t a = 0; a < out.cliques[k].size(); ++a) {
      const int node = out.cliques[k][a];
      sum.row(node) += P.row(static_cast<Eigen::Index>(a));
      count(node) += 1.0;
    }
    merged[k] = 1;
    out.merged.push_back(static_cast<int>(k));
  };
  // cliques[0] is the largest (ties: lexicographically first); its MDS frame becomes the map's.
  addToMap(0, Rigid2d{});

  for (;;) {
    // Pick the best qualifying clique now; merging changes the shared counts, so re-scan each time.
    std::size_t best = out.cliques.size();
    std::size_t best_shared = 0;
    std::size_t best_size = 0;
    Rigid2d best_fit;
    for (std::size_t k = 0; k < out.cliques.size(); ++k) {
      if (merged[k]) continue;
      std::vector<Eigen::Index> rows;
      for (std::size_t a = 0; a < out.cliques[k].size(); ++a) {
        if (count(out.cliques[k][a]) > 0.0) rows.push_back(static_cast<Eigen::Index>(a));
      }
      const std::size_t shared = rows.size();
      const std::size_t size = out.cliques[k].size();
      if (static_cast<int>(shared) < options.min_shared) continue;
      // Strictly better only, so ties keep the earlier clique; a clique refused below does not
      // raise the bar for the ones after it.
      const bool better = shared > best_shared || (shared == best_shared && size > best_size);
      if (!better) continue;
      MatX src(static_cast<Eigen::Index>(shared), 2);
      MatX dst(static_cast<Eigen::Index>(shared), 2);
      for (std::size_t s = 0; s < shared; ++s) {
        src.row(static_cast<Eigen::Index>(s)) = sub_maps[k].row(rows[s]);
        dst.row(static_cast<Eigen::Index>(s)) = mapPosition(out.cliques[k][static_cast<std::size_t>(rows[s])]).transpose();
      }
      // A nearly collinear overlap leaves the mirror image almost as good a fit: refuse it.
      if (!(spreadAcrossBestLine(src) > options.min_shared_spread_m)) continue;
      const Rigid2d fit = fitRigid2d(src, dst, options.allow_reflection);
      if (!(fit.rms_m <= options.max_fit_rms_m)) continue;
      best = k;
      best_shared = shared;
      best_size = size;
      best_fit = fit;
    }
    if (best == out.cliques.size()) break;
    addToMap(best, best_fit);
  }

  std::vector<int> localized;
  for (int i = 0; i < n; ++i) {
    if (count(i) > 0.0) {
      localized.push_back(i);
      out.points.row(i) = mapPosition(i).transpose();
    } else {
      out.left_out.push_back(i);
    }
  }
  out.localized = localized;

  const MatX D_loc = subMatrix(D, localized);
  const MatX W_loc = subMatrix(W, localized);
  MatX X_loc(static_cast<Eigen::Index>(localized.size()), 2);
  for (std::size_t a = 0; a < localized.size(); ++a) X_loc.row(static_cast<Eigen::Index>(a)) = out.points.row(localized[a]);
  if (options.refine) {
    // SMACOF centres its output; move the refined map back onto the patched one so the frame stays
    // that of the base clique (merged[0]) (a rotation-only fit: the refinement does not mirror).
    const SmacofResult refined = smacof(D_loc, W_loc, X_loc, options.smacof);
    if (refined.ok && refined.stress <= mdsStress(D_loc, W_loc, X_loc)) {
      const Rigid2d back = fitRigid2d(refined.points, X_loc, /*allow_reflection=*/false);
      X_loc = applyRigid2d(back, refined.points);
      for (std::size_t a = 0; a < localized.size(); ++a) out.points.row(localized[a]) = X_loc.row(static_cast<Eigen::Index>(a));
    }
  }
  out.stress = mdsStress(D_loc, W_loc, X_loc);
  out.ok = true;
  out.message = "merged " + std::to_string(out.merged.size()) + " of " + std::to_string(out.cliques.size()) +
                " cliques; localized " + std::to_string(localized.size()) + " of " + std::to_string(n) + " nodes";
  return out;
}

}  // namespace rolab

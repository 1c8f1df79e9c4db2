#pragma once
/// @file mds.h
/// @brief Multidimensional scaling for 2-D self-localization, and the pieces of the Djugash
/// "virtual nodes" pipeline: maximal cliques of the distance graph, MDS per clique, and patching
/// of the clique sub-maps into one map.
///
/// Nodes are indexed 0..n−1 by the caller (beacons and virtual nodes alike: a virtual node is a
/// robot corner, joined to other corners by odometry distances and to beacons by ranges). The
/// distance graph is given as two symmetric n×n matrices:
///   D(i, j)  [m] measured distance between nodes i and j (read only where W(i, j) > 0),
///   W(i, j)  ≥ 0 weight of that distance; 0 means "unknown". The diagonals are ignored.
/// buildDistanceMatrices() makes them from a list of measurements (averaging repeats).
///
/// Points are n×2 matrices, row i = node i, in [m]. MDS determines a configuration only up to a
/// rigid motion *and a reflection*: every frame returned here is arbitrary, and comparisons (or
/// initialization of a filter) need a rigid fit with reflection allowed (align2d.h).
///
/// Stress (raw, Kruskal's σ_r): σ(X) = Σ_{i<j} W(i,j) (‖x_i − x_j‖ − D(i,j))²  [m²].
///
/// Everything is deterministic (no random starts), single-threaded, and owns nothing: inputs are
/// read, results are returned by value. Sizes are small (n ≲ 60); complexities are stated per call.
#include <limits>
#include <string>
#include <vector>

#include "core/types.h"

namespace rolab {

// --------------------------------------------------------------------------- distance graph ----
/// One measured distance between nodes i and j (indices into the caller's node list).
struct NodeDistance {
  int i = 0;
  int j = 0;
  double distance_m = 0.0;  ///< [m] ≥ 0
};

struct DistanceMatrices {
  MatX distance;     ///< n×n, symmetric; mean of the measurements of each pair, 0 where unknown
  MatX weight;       ///< n×n, symmetric; number of measurements of each pair, 0 where unknown
  int skipped = 0;   ///< measurements dropped: i == j, an index outside [0, n), or a distance
                     ///< that is negative or not finite
};

/// Average repeated measurements of a pair (weight = their count, so a pair measured k times
/// weighs like k independent measurements in the stress). O(n² + m).
DistanceMatrices buildDistanceMatrices(int n, const std::vector<NodeDistance>& distances);

/// Raw stress of configuration X (n×2) over the known entries. O(n²).
double mdsStress(const MatX& D, const MatX& W, const MatX& X);

// ------------------------------------------------------------------------------ classical MDS ----
struct ClassicalMdsResult {
  MatX points;                    ///< n×2, centred on the origin, arbitrary rotation/reflection
  Vec2 eigenvalues = Vec2::Zero();///< [m²] the two largest eigenvalues of B (λ1 ≥ λ2); λ2 ≈ 0:
                                  ///< the points are (nearly) collinear
  double stress = 0.0;            ///< [m²] raw stress over all pairs (all weights 1)
};

/// Classical (Torgerson) MDS of a full n×n distance matrix D (symmetric, finite, n ≥ 1):
/// B = −½ J D∘D J with J = I − 11ᵀ/n, X = [v1 √λ1⁺, v2 √λ2⁺] from the top-2 eigenpairs (negative
/// eigenvalues are clamped to 0). Exact distances of a planar configuration are reproduced exactly
/// (up to rounding). Each eigenvector's sign is fixed so that its largest-magnitude entry is
/// positive, so the output does not depend on the eigensolver's sign choice. O(n³).
ClassicalMdsResult classicalMds(const MatX& D);

// ----------------------------------------------------------------------------- missing entries ----
/// Shortest-path completion (Floyd–Warshall over the edges with W > 0, edge length D): the
/// returned full matrix has D where known, the shortest path length elsewhere (an over-estimate of
/// the Euclidean distance, good enough to start MDS), 0 on the diagonal and +∞ between nodes in
/// different components. O(n³).
MatX shortestPathCompletion(const MatX& D, const MatX& W);

/// SMACOF (de Leeuw's majorization; Guttman transform X ← V⁺ B(X) X with the weighted Laplacian V).
/// The stress never increases from one iterate to the next — guaranteed by the majorization, and
/// recorded in `stress_history` so callers and tests can see it. SMACOF is reliable far from the
/// solution but only linearly convergent (thousands of iterations on sparse graphs), so an optional
/// Gauss–Newton polish (Levenberg–Marquardt on the residuals √W(i,j)·(‖x_i − x_j‖ − D(i,j)), through
/// RangeModel::range) finishes from the SMACOF result; it is kept only if it lowers the stress.
struct SmacofOptions {
  int max_iterations = 300;          ///< SMACOF iterations, ≥ 0 (the polish finishes the job)
  double relative_tolerance = 1e-10; ///< stop SMACOF when (σ_k − σ_{k+1}) ≤ tol · σ_k, ≥ 0
  double absolute_tolerance = 1e-24; ///< [m²] stop when σ ≤ this (exact data), ≥ 0
  bool record_history = true;        ///< fill SmacofResult::stress_history
  int polish_iterations = 100;       ///< Gauss–Newton (LM) iterations after SMACOF, ≥ 0; 0: no polish

  bool validate(std::string* error) const;
};

struct SmacofResult {
  bool ok = false;            ///< false: bad input (message says why); points are then X0 (or empty)
  MatX points;                ///< n×2, centred on the origin
  double initial_stress = 0;  ///< [m²] σ of the start configuration
  double stress = 0;          ///< [m²] σ of `points` (after the polish, if any)
  int iterations = 0;         ///< SMACOF iterations (Guttman transforms) applied
  int polish_iterations = 0;  ///< LM iterations of the polish (0 when off or rejected)
  bool polished = false;      ///< the polish ran and lowered the stress
  bool converged = false;     ///< SMACOF met a tolerance before max_iterations, or the polish converged
  std::vector<double> stress_history;  ///< SMACOF only: σ(X_0), σ(X_1), …, σ(X_iterations) when
                                       ///< recorded (non-increasing); `stress` ≤ its last entry
  std::string message;
};

/// SMACOF from the start configuration X0 (n×2). The graph of known entries must be connected (the
/// problem splits into independent pieces otherwise; ok = false). O(n³) once, then O(n²) per SMACOF
/// iteration and O(n³) per polish iteration.
SmacofResult smacof(const MatX& D, const MatX& W, const MatX& X0, const SmacofOptions& options = {});

/// MDS with missing distances: classical MDS on the shortest-path completion, then SMACOF (and the
/// polish) on the known entries only. A shape determined by the known distances (globally rigid
/// graph) is recovered from exact distances up to the rigid motion/reflection, unless the start
/// falls in another local minimum of the stress. That is rare for range-limited graphs (the beacon
/// case: ~1 in 100 random 12–15 node layouts with half the pairs missing) but common for near-minimal
/// graphs (~40 % of random trilateration graphs fold): check `stress`, or start smacof() from
/// patchCliqueMaps() instead, which is what the virtual-node pipeline does.
SmacofResult mdsWithMissing(const MatX& D, const MatX& W, const SmacofOptions& options = {});

// ------------------------------------------------------------------------------------ cliques ----
/// All maximal cliques with at least `min_size` nodes of the graph with an edge i–j wherever
/// W(i, j) > 0 (i ≠ j; W symmetric). Bron–Kerbosch with Tomita pivoting, pruned when a branch cannot
/// reach min_size. Each clique is sorted ascending; the list is sorted by size (largest first),
/// then lexicographically. Worst case O(3^{n/3}), trivial for the n ≲ 60 sparse graphs here.
std::vector<std::vector<int>> findMaximalCliques(const MatX& W, int min_size = 4);

// ----------------------------------------------------------------------------------- patching ----
struct PatchOptions {
  int min_clique_size = 4;      ///< cliques smaller than this are not used, ≥ 3
  int min_shared = 3;           ///< nodes a clique must share with the map to be merged; ≥ 3 when
                                ///< reflections are allowed (2 points cannot tell a mirror), ≥ 2
  bool allow_reflection = true; ///< MDS sub-maps come in either handedness: leave this on
  double min_shared_spread_m = 0.05;  ///< [m] the shared nodes' RMS distance from their best line
                                      ///< (in the sub-map) must exceed this, so a nearly collinear
                                      ///< overlap cannot flip a sub-map; ≥ 0
  double max_fit_rms_m = std::numeric_limits<double>::infinity();  ///< [m] a merge whose rigid fit
                                      ///< on the shared nodes has a larger RMS is refused; > 0
  bool refine = true;           ///< finish with SMACOF over all known distances among the
                                ///< localized nodes, started from the patched map
  SmacofOptions smacof = {};    ///< for the refinement

  bool validate(std::string* error) const;
};

struct PatchResult {
  bool ok = false;              ///< false: bad options or input, or no clique of min_clique_size
  MatX points;                  ///< n×2; rows of localized nodes hold their coordinates in the
                                ///< frame of the first (largest) clique's MDS; other rows are NaN
  std::vector<int> localized;   ///< ascending
  std::vector<int> left_out;    ///< ascending; nodes in no merged clique
  std::vector<std::vector<int>> cliques;  ///< every maximal clique ≥ min_clique_size (findMaximalCliques order)
  std::vector<int> merged;      ///< indices into `cliques`, in merge order (merged[0]: the base clique the others are fitted onto)
  double stress = 0.0;          ///< [m²] raw stress over the known distances among localized nodes
  std::string message;
};

/// The Djugash patching: solve each maximal clique with classical MDS, seed the map with the
/// largest clique, then repeatedly merge the unmerged clique sharing the most nodes with the map
/// (ties: the larger clique, then the earlier one in `cliques`) by the best rigid 2-D fit of its
/// shared nodes (reflection allowed, see PatchOptions), until no clique qualifies. A node seen by
/// several merged cliques keeps the mean of its transformed positions. Then optionally refine.
/// O(c·n² + n³) for c cliques, plus the clique search.
PatchResult patchCliqueMaps(const MatX& D, const MatX& W, const PatchOptions& options = {});

}  // namespace rolab

#pragma once
// A k-d tree over 3D points for exact nearest-neighbour search, and the cached k-d tree of Nüchter, Lingemann
// and Hertzberg, "Cached k-d tree search for ICP algorithms" (3DIM 2007).
//
// Results are exact and deterministic: neighbours are ordered by (squared distance, index), so among points at
// the same distance the one with the smaller index comes first -- the same answer as a brute-force scan, whatever
// the traversal order. All queries are const and safe to run concurrently.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace tilam {

/// One search result. Squared distances are computed as ((p.x - q.x)² + (p.y - q.y)²) + (p.z - q.z)², in
/// this order, so that they can be compared bit for bit.
struct Neighbor {
  std::uint32_t index = 0;        ///< index of the point in the vector the tree was built from
  double squared_distance = 0.0;  ///< squared distance to the query, m²
};

/// A k-d tree built once over a vector of points (the tree keeps its own copy, reordered leaf by leaf so that
/// a leaf's points are contiguous). Build: O(n log n), median split on the axis of largest extent, in parallel
/// on the calling TBB arena (or on `num_threads` threads). Queries are const and thread-safe.
class KdTree {
 public:
  /// Identifies a leaf for the cached search; kNoLeaf means "no cached leaf yet: start at the root".
  using LeafId = std::uint32_t;
  static constexpr LeafId kNoLeaf = std::numeric_limits<LeafId>::max();
  static constexpr int kDefaultLeafSize = 12;

  /// An empty tree: every query returns nothing.
  KdTree() = default;
  /// Builds the tree. Throws std::invalid_argument when a point is not finite, when there are 2^32 or more
  /// points, or when leaf_size is not in [1, 256]. num_threads = 0 runs on the calling arena (all cores by
  /// default).
  explicit KdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size = kDefaultLeafSize, int num_threads = 0);

  std::size_t size() const noexcept { return points_.size(); }
  bool empty() const noexcept { return points_.empty(); }
  /// The point with the given (original) index.
  const Eigen::Vector3d& point(std::size_t index) const { return points_[slot_of_[index]]; }

  /// The nearest point within max_distance_m (inclusive), or nothing. For every query: a non-finite query
  /// finds nothing, a negative or NaN distance throws std::invalid_argument.
  std::optional<Neighbor> nearest(const Eigen::Vector3d& query,
                                  double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// The k nearest points within max_distance_m, nearest first, written to out[0..returned count).
  /// Allocation-free; `out` must have room for k entries.
  std::size_t knn(const Eigen::Vector3d& query, std::size_t k, Neighbor* out,
                  double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// As above, into a new vector.
  std::vector<Neighbor> knn(const Eigen::Vector3d& query, std::size_t k,
                            double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// All points within radius_m (inclusive), nearest first.
  std::vector<Neighbor> radius(const Eigen::Vector3d& query, double radius_m) const;

  /// Cached search (Nüchter et al. 2007): starts at leaf `start` (kNoLeaf: at the root), and backtracks up
  /// through the parents only until the ball around the query of the current search radius lies inside the
  /// node's cell. Returns exactly what `nearest` returns, and sets `start` to the leaf holding the result
  /// (unchanged when nothing is found), ready for the next query of the same source point.
  std::optional<Neighbor> nearestCached(const Eigen::Vector3d& query, LeafId& start,
                                        double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// The cached variant of knn: exactly the result of `knn`; `start` is set to the leaf holding the nearest.
  std::size_t knnCached(const Eigen::Vector3d& query, std::size_t k, Neighbor* out, LeafId& start,
                        double max_distance_m = std::numeric_limits<double>::infinity()) const;
  /// The leaf holding the point with the given (original) index: the natural cache entry for self-queries.
  LeafId leafOf(std::size_t index) const { return leaf_of_slot_[slot_of_[index]]; }
  /// The original indices in the tree's storage order (leaf by leaf): querying the tree's own points in this
  /// order keeps consecutive queries in the same part of the tree, which is kind to the caches.
  const std::vector<std::uint32_t>& storageOrder() const noexcept { return index_of_; }

 private:
  struct Node {
    double split = 0.0;        // inner node: split coordinate
    std::uint32_t a = 0;       // inner: right child (the left child is the next node); leaf: first slot
    std::uint32_t b = 0;       // leaf: one past the last slot
    std::uint32_t parent = 0;  // root: itself
    std::int32_t axis = -1;    // inner: 0, 1, 2; leaf: -1
  };
  struct Cell {
    Eigen::Vector3d lo;
    Eigen::Vector3d hi;
  };
  template <class Set>
  void searchFrom(std::uint32_t node, const Eigen::Vector3d& q, double cell_sq, Eigen::Vector3d& offset,
                  Set& set) const;
  template <class Set>
  void searchLeaf(std::uint32_t node, const Eigen::Vector3d& q, Set& set) const;
  template <class Set>
  void searchRoot(const Eigen::Vector3d& q, Set& set) const;
  template <class Set>
  void searchCached(const Eigen::Vector3d& q, LeafId start, Set& set) const;
  void build(std::uint32_t node, std::uint32_t parent, std::uint32_t begin, std::uint32_t end, const Cell& cell);

  int leaf_size_ = kDefaultLeafSize;
  std::vector<Eigen::Vector3d> points_;      // reordered: leaf by leaf
  std::vector<std::uint32_t> index_of_;      // slot -> original index
  std::vector<std::uint32_t> slot_of_;       // original index -> slot
  std::vector<std::uint32_t> leaf_of_slot_;  // slot -> leaf node
  std::vector<Node> nodes_;                  // preorder
  std::vector<Cell> cells_;                  // per node: the region of space it covers (closed box)
};

/// The cached k-d tree as a search object over an ICP run: one leaf cache entry per query slot (per source
/// point), kept across iterations. Concurrent calls are safe as long as they use different slots.
/// It saves the descent from the root, which is cheap next to the backtracking both searches do; on real
/// scans it is not faster than the plain search (docs/method.md §Deviations).
class CachedKdTree {
 public:
  CachedKdTree(const KdTree& tree, std::size_t num_slots) : tree_(&tree), leaves_(num_slots, KdTree::kNoLeaf) {}
  /// Exactly KdTree::nearest, starting from where this slot's previous query ended.
  std::optional<Neighbor> nearest(std::size_t slot, const Eigen::Vector3d& query,
                                  double max_distance_m = std::numeric_limits<double>::infinity()) {
    return tree_->nearestCached(query, leaves_[slot], max_distance_m);
  }
  /// Forgets every cached leaf.
  void reset() { leaves_.assign(leaves_.size(), KdTree::kNoLeaf); }

 private:
  const KdTree* tree_;
  std::vector<KdTree::LeafId> leaves_;
};

}  // namespace tilam

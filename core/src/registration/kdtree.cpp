#include "tilam/core/registration/kdtree.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <tbb/parallel_invoke.h>

#include "parallel.h"

namespace tilam {
namespace {

// A subtree is skipped, or the backtracking of the cached search stops, only when the bound is beaten by more
// than this relative margin: the distance of a cell and of a point on its face are summed in different orders
// and may differ in the last bits, and a tie must never be decided by rounding.
constexpr double kShrink = 1.0 - 1e-12;
// Below this many points a subtree is built on the calling thread.
constexpr std::uint32_t kParallelBuildPoints = 8192;
constexpr int kMaxLeafSize = 256;  // keeps leaves small enough to scan; any larger value would be a mistake

// The number of nodes of a subtree over n points: the shape depends on n only (median split by count).
std::uint32_t nodeCount(std::uint32_t n, std::uint32_t leaf_size) {
  if (n <= leaf_size) return 1;
  return 1 + nodeCount(n / 2, leaf_size) + nodeCount(n - n / 2, leaf_size);
}

double checkedSquaredRadius(double max_distance_m) {
  if (!(max_distance_m >= 0.0)) throw std::invalid_argument("KdTree: search distance must be >= 0");
  return max_distance_m * max_distance_m;
}

// Result sets: ordered by (squared distance, index); bound() is the squared radius a candidate must not exceed.
struct NearestSet {
  double worst_sq;
  std::uint32_t worst_index = std::numeric_limits<std::uint32_t>::max();
  bool found = false;

  explicit NearestSet(double max_sq) : worst_sq(max_sq) {}
  double bound() const { return worst_sq; }
  void add(double d2, std::uint32_t index) {
    if (d2 < worst_sq || (d2 == worst_sq && index < worst_index)) {
      worst_sq = d2;
      worst_index = index;
      found = true;
    }
  }
};

struct KnnSet {
  Neighbor* out;
  std::size_t k;
  std::size_t count = 0;
  double worst_sq;  // max_sq until k are found, then the k-th distance

  KnnSet(Neighbor* o, std::size_t kk, double max_sq) : out(o), k(kk), worst_sq(max_sq) {}
  double bound() const { return worst_sq; }
  static bool before(double d2, std::uint32_t index, const Neighbor& n) {
    return d2 < n.squared_distance || (d2 == n.squared_distance && index < n.index);
  }
  void add(double d2, std::uint32_t index) {
    if (count == k && !before(d2, index, out[k - 1])) return;
    std::size_t i = count < k ? count++ : k - 1;
    while (i > 0 && before(d2, index, out[i - 1])) {
      out[i] = out[i - 1];
      --i;
    }
    out[i] = Neighbor{index, d2};
    if (count == k) worst_sq = out[k - 1].squared_distance;
  }
};

struct RadiusSet {
  std::vector<Neighbor>* out;
  double r_sq;
  double bound() const { return r_sq; }
  void add(double d2, std::uint32_t index) { out->push_back(Neighbor{index, d2}); }
};

bool prunes(double cell_sq, double bound) { return cell_sq * kShrink > bound; }

// Partially orders p[0..n) (and idx alongside) on `axis` so that p[k] is the element a full sort would put
// there, with p[0..k) <= p[k] <= p(k..n) (Hoare's FIND with a median-of-three pivot). In place: the build needs
// no memory beyond the tree's own arrays.
void selectOnAxis(Eigen::Vector3d* p, std::uint32_t* idx, std::uint32_t n, std::uint32_t k, int axis) {
  std::uint32_t l = 0;
  std::uint32_t r = n - 1;
  const auto swap = [&](std::uint32_t a, std::uint32_t b) {
    std::swap(p[a], p[b]);
    std::swap(idx[a], idx[b]);
  };
  while (l < r) {
    const double a = p[l][axis];
    const double b = p[k][axis];
    const double c = p[r][axis];
    const double x = std::max(std::min(a, b), std::min(std::max(a, b), c));
    std::uint32_t i = l;
    std::uint32_t j = r;
    do {
      while (p[i][axis] < x) ++i;
      while (x < p[j][axis]) --j;
      if (i <= j) {
        swap(i, j);
        ++i;
        if (j == 0) break;
        --j;
      }
    } while (i <= j);
    if (j < k) l = i;
    if (k < i) r = j;
  }
}

}  // namespace

KdTree::KdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size, int num_threads) : leaf_size_(leaf_size) {
  if (leaf_size < 1 || leaf_size > kMaxLeafSize) throw std::invalid_argument("KdTree: leaf_size must be in [1, 256]");
  if (points.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("KdTree: too many points (" + std::to_string(points.size()) + ")");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw std::invalid_argument("KdTree: point " + std::to_string(i) + " has a non-finite coordinate");
  }
  if (points.empty()) return;

  const auto n = static_cast<std::uint32_t>(points.size());
  points_ = points;
  index_of_.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) index_of_[i] = i;
  const std::uint32_t num_nodes = nodeCount(n, static_cast<std::uint32_t>(leaf_size));
  nodes_.resize(num_nodes);
  cells_.resize(num_nodes);
  leaf_of_slot_.resize(n);

  const double inf = std::numeric_limits<double>::infinity();
  const Cell root{Eigen::Vector3d::Constant(-inf), Eigen::Vector3d::Constant(inf)};
  detail::runWithThreads(num_threads, [&] { build(0, 0, 0, n, root); });
  slot_of_.resize(n);
  for (std::uint32_t s = 0; s < n; ++s) slot_of_[index_of_[s]] = s;
}

// Median split on the axis of largest extent; the node numbering is the preorder (left child = node + 1), and
// a subtree's node count follows from its point count, so both halves can be built at once.
void KdTree::build(std::uint32_t node, std::uint32_t parent, std::uint32_t begin, std::uint32_t end, const Cell& cell) {
  Node& nd = nodes_[node];
  nd.parent = parent;
  cells_[node] = cell;
  const std::uint32_t count = end - begin;
  if (count <= static_cast<std::uint32_t>(leaf_size_)) {
    nd.axis = -1;
    nd.a = begin;
    nd.b = end;
    for (std::uint32_t s = begin; s < end; ++s) leaf_of_slot_[s] = node;
    return;
  }
  Eigen::Vector3d lo = points_[begin];
  Eigen::Vector3d hi = lo;
  for (std::uint32_t s = begin + 1; s < end; ++s) {
    lo = lo.cwiseMin(points_[s]);
    hi = hi.cwiseMax(points_[s]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const std::uint32_t half = count / 2;
  selectOnAxis(points_.data() + begin, index_of_.data() + begin, count, half, axis);
  const std::uint32_t mid = begin + half;
  nd.axis = axis;
  nd.split = points_[mid][axis];
  const std::uint32_t left = node + 1;
  const std::uint32_t right = left + nodeCount(half, static_cast<std::uint32_t>(leaf_size_));
  nd.a = right;
  Cell left_cell = cell;
  left_cell.hi[axis] = nd.split;
  Cell right_cell = cell;
  right_cell.lo[axis] = nd.split;
  if (count >= kParallelBuildPoints) {
    tbb::parallel_invoke([&] { build(left, node, begin, mid, left_cell); },
                         [&] { build(right, node, mid, end, right_cell); });
  } else {
    build(left, node, begin, mid, left_cell);
    build(right, node, mid, end, right_cell);
  }
}

// The documented distance, ((p.x - q.x)² + (p.y - q.y)²) + (p.z - q.z)².
inline double squaredDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  const double dx = p.x() - q.x();
  const double dy = p.y() - q.y();
  const double dz = p.z() - q.z();
  return (dx * dx + dy * dy) + dz * dz;
}

template <class Set>
void KdTree::searchLeaf(std::uint32_t node, const Eigen::Vector3d& q, Set& set) const {
  const Node& nd = nodes_[node];
  for (std::uint32_t s = nd.a; s < nd.b; ++s) {
    const double d2 = squaredDistance(points_[s], q);
    if (d2 <= set.bound()) set.add(d2, index_of_[s]);
  }
}

// Depth-first search below `node` with the incremental cell distance of Arya and Mount: `offset` holds, per
// axis, how far the query lies outside the node's cell, and cell_sq = |offset|².
template <class Set>
void KdTree::searchFrom(std::uint32_t node, const Eigen::Vector3d& q, double cell_sq, Eigen::Vector3d& offset,
                        Set& set) const {
  const Node& nd = nodes_[node];
  if (nd.axis < 0) {
    searchLeaf(node, q, set);
    return;
  }
  const double diff = q[nd.axis] - nd.split;
  const std::uint32_t near_child = diff < 0.0 ? node + 1 : nd.a;
  const std::uint32_t far_child = diff < 0.0 ? nd.a : node + 1;
  searchFrom(near_child, q, cell_sq, offset, set);
  const double old = offset[nd.axis];
  const double far_sq = cell_sq - old * old + diff * diff;
  if (prunes(far_sq, set.bound())) return;
  offset[nd.axis] = diff;
  searchFrom(far_child, q, far_sq, offset, set);
  offset[nd.axis] = old;
}

template <class Set>
void KdTree::searchRoot(const Eigen::Vector3d& q, Set& set) const {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  searchFrom(0, q, 0.0, offset, set);
}

// Nüchter et al. 2007, sec. 3: search the cached leaf first, then climb through the parents, searching each
// sibling subtree, until the ball of the current bound lies strictly inside the cell of the node reached (then
// no point outside that node can be in the result) or the root is reached.
template <class Set>
void KdTree::searchCached(const Eigen::Vector3d& q, LeafId start, Set& set) const {
  if (start >= nodes_.size() || nodes_[start].axis >= 0) {
    searchRoot(q, set);
    return;
  }
  searchLeaf(start, q, set);
  std::uint32_t node = start;
  while (node != 0) {
    const double bound = set.bound();
    const Cell& cell = cells_[node];
    bool inside = bound < std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3 && inside; ++a) {
      const double d_lo = q[a] - cell.lo[a];
      const double d_hi = cell.hi[a] - q[a];
      inside = d_lo > 0.0 && d_hi > 0.0 && d_lo * d_lo * kShrink > bound && d_hi * d_hi * kShrink > bound;
    }
    if (inside) return;
    const std::uint32_t parent = nodes_[node].parent;
    const std::uint32_t sibling = node == parent + 1 ? nodes_[parent].a : parent + 1;
    const Cell& sc = cells_[sibling];
    Eigen::Vector3d offset;
    for (int a = 0; a < 3; ++a) {
      offset[a] = q[a] < sc.lo[a] ? q[a] - sc.lo[a] : (q[a] > sc.hi[a] ? q[a] - sc.hi[a] : 0.0);
    }
    const double cell_sq = offset.squaredNorm();
    if (!prunes(cell_sq, set.bound())) searchFrom(sibling, q, cell_sq, offset, set);
    node = parent;
  }
}

std::optional<Neighbor> KdTree::nearest(const Eigen::Vector3d& query, double max_distance_m) const {
  NearestSet set(checkedSquaredRadius(max_distance_m));
  if (empty() || !query.allFinite()) return std::nullopt;
  searchRoot(query, set);
  if (!set.found) return std::nullopt;
  return Neighbor{set.worst_index, set.worst_sq};
}

std::size_t KdTree::knn(const Eigen::Vector3d& query, std::size_t k, Neighbor* out, double max_distance_m) const {
  KnnSet set(out, k, checkedSquaredRadius(max_distance_m));
  if (empty() || k == 0 || !query.allFinite()) return 0;
  searchRoot(query, set);
  return set.count;
}

std::vector<Neighbor> KdTree::knn(const Eigen::Vector3d& query, std::size_t k, double max_distance_m) const {
  std::vector<Neighbor> out(std::min(k, size()));
  out.resize(knn(query, out.size(), out.data(), max_distance_m));
  return out;
}

std::vector<Neighbor> KdTree::radius(const Eigen::Vector3d& query, double radius_m) const {
  std::vector<Neighbor> out;
  RadiusSet set{&out, checkedSquaredRadius(radius_m)};
  if (empty() || !query.allFinite()) return out;
  searchRoot(query, set);
  std::sort(out.begin(), out.end(), [](const Neighbor& x, const Neighbor& y) {
    return x.squared_distance < y.squared_distance || (x.squared_distance == y.squared_distance && x.index < y.index);
  });
  return out;
}

std::optional<Neighbor> KdTree::nearestCached(const Eigen::Vector3d& query, LeafId& start,
                                              double max_distance_m) const {
  NearestSet set(checkedSquaredRadius(max_distance_m));
  if (empty() || !query.allFinite()) return std::nullopt;
  searchCached(query, start, set);
  if (!set.found) return std::nullopt;
  start = leafOf(set.worst_index);
  return Neighbor{set.worst_index, set.worst_sq};
}

std::size_t KdTree::knnCached(const Eigen::Vector3d& query, std::size_t k, Neighbor* out, LeafId& start,
                              double max_distance_m) const {
  KnnSet set(out, k, checkedSquaredRadius(max_distance_m));
  if (empty() || k == 0 || !query.allFinite()) return 0;
  searchCached(query, start, set);
  if (set.count > 0) start = leafOf(out[0].index);
  return set.count;
}

}  // namespace tilam

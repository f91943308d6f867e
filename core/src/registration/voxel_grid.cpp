#include "tilam/core/registration/voxel_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

namespace tilam {
namespace {

constexpr double kMaxVoxelCoordinate = 4.6e18;  // < 2^62
constexpr int kPackBits = 21;                   // per axis, for keys packed into 64 bits
constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ULL;

struct WideKey {
  std::int64_t x, y, z;
  bool operator==(const WideKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

std::uint64_t mix(std::uint64_t k) { return k * kGolden; }
std::uint64_t mix(const WideKey& k) {
  return mix(static_cast<std::uint64_t>(k.x) ^
             mix(static_cast<std::uint64_t>(k.y) ^ mix(static_cast<std::uint64_t>(k.z))));
}

// Open addressing (linear probing) from key to voxel number; voxel numbers are given in order of first insertion.
// The table grows by doubling at half load, so its memory follows the number of voxels, not of points.
template <class Key>
class VoxelTable {
 public:
  explicit VoxelTable(std::size_t expected) {
    while ((std::size_t{1} << bits_) < 2 * expected) ++bits_;
    slots_.assign(std::size_t{1} << bits_, kEmpty);
    keys_.reserve(expected);
  }
  // The voxel number of `key` and whether it is new.
  std::pair<std::uint32_t, bool> insert(const Key& key) {
    std::size_t s = slot(key);
    while (slots_[s] != kEmpty) {
      if (keys_[slots_[s]] == key) return {slots_[s], false};
      s = (s + 1) & (slots_.size() - 1);
    }
    const auto v = static_cast<std::uint32_t>(keys_.size());
    slots_[s] = v;
    keys_.push_back(key);
    if (2 * keys_.size() > slots_.size()) grow();
    return {v, true};
  }

 private:
  static constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
  std::size_t slot(const Key& key) const { return static_cast<std::size_t>(mix(key) >> (64 - bits_)); }
  void grow() {
    ++bits_;
    slots_.assign(std::size_t{1} << bits_, kEmpty);
    for (std::uint32_t v = 0; v < keys_.size(); ++v) {
      std::size_t s = slot(keys_[v]);
      while (slots_[s] != kEmpty) s = (s + 1) & (slots_.size() - 1);
      slots_[s] = v;
    }
  }
  int bits_ = 10;
  std::vector<std::uint32_t> slots_;
  std::vector<Key> keys_;
};

// floor(x * inv) as an integer, for |x * inv| < kMaxVoxelCoordinate (checked by the caller through `ok`).
inline std::int64_t voxelIndex(double x, double inv, bool& ok) {
  const double c = x * inv;
  ok = ok && std::abs(c) < kMaxVoxelCoordinate;  // false for NaN and infinities too
  if (!ok) return 0;
  const auto t = static_cast<std::int64_t>(c);
  return t - (static_cast<double>(t) > c ? 1 : 0);
}

inline WideKey wideKey(const Eigen::Vector3d& p, double inv, bool& ok) {
  return WideKey{voxelIndex(p.x(), inv, ok), voxelIndex(p.y(), inv, ok), voxelIndex(p.z(), inv, ok)};
}

[[noreturn]] void throwBadPoint(std::size_t i) {
  throw std::invalid_argument("voxel reduction: point " + std::to_string(i) +
                              " is not finite or too far from the origin for the voxel size");
}

// Calls visit(point index, voxel number, is_new) for every point, in input order. Should the packed keys not
// suffice, restart() is called and the sequence starts again from the first point.
template <class Visit, class Restart>
void forEachVoxel(const std::vector<Eigen::Vector3d>& points, double voxel_size_m, Visit&& visit, Restart&& restart) {
  if (!(voxel_size_m > 0.0) || !std::isfinite(voxel_size_m))
    throw std::invalid_argument("voxel reduction: voxel_size_m must be > 0 and finite");
  const double inv = 1.0 / voxel_size_m;
  const std::size_t n = points.size();
  if (n == 0) return;
  const std::size_t expected = std::max<std::size_t>(n / 16, 512);

  // A cloud spans far fewer than 2^20 voxels per axis around its first point: then keys pack into 64 bits.
  // Consecutive points (scan order) often share a voxel, so the last voxel is checked before the table.
  bool ok = true;
  const WideKey origin = wideKey(points[0], inv, ok);
  if (!ok) throwBadPoint(0);
  const std::int64_t half_range = std::int64_t{1} << (kPackBits - 1);
  {
    VoxelTable<std::uint64_t> table(expected);
    std::uint64_t last_key = 0;
    std::uint32_t last_voxel = std::numeric_limits<std::uint32_t>::max();
    std::size_t i = 0;
    for (; i < n; ++i) {
      const WideKey k = wideKey(points[i], inv, ok);
      if (!ok) throwBadPoint(i);
      const std::int64_t dx = k.x - origin.x + half_range;
      const std::int64_t dy = k.y - origin.y + half_range;
      const std::int64_t dz = k.z - origin.z + half_range;
      const std::int64_t limit = std::int64_t{1} << kPackBits;
      if (dx < 0 || dy < 0 || dz < 0 || dx >= limit || dy >= limit || dz >= limit) break;
      const std::uint64_t key = static_cast<std::uint64_t>(dx) << (2 * kPackBits) |
                                static_cast<std::uint64_t>(dy) << kPackBits | static_cast<std::uint64_t>(dz);
      if (key == last_key && last_voxel != std::numeric_limits<std::uint32_t>::max()) {
        visit(i, last_voxel, false);
        continue;
      }
      const auto [v, is_new] = table.insert(key);
      last_key = key;
      last_voxel = v;
      visit(i, v, is_new);
    }
    if (i == n) return;
  }
  // Rare: a cloud wider than 2^20 voxels. Start again with full keys; the visitor sees the same sequence.
  restart();
  VoxelTable<WideKey> table(expected);
  for (std::size_t i = 0; i < n; ++i) {
    const WideKey k = wideKey(points[i], inv, ok);
    if (!ok) throwBadPoint(i);
    const auto [v, is_new] = table.insert(k);
    visit(i, v, is_new);
  }
}

}  // namespace

std::vector<Eigen::Vector3d> voxelCentroids(const std::vector<Eigen::Vector3d>& points, double voxel_size_m) {
  std::vector<Eigen::Vector3d> sums;
  std::vector<std::uint32_t> counts;
  sums.reserve(std::max<std::size_t>(points.size() / 16, 512));
  counts.reserve(sums.capacity());
  forEachVoxel(
      points, voxel_size_m,
      [&](std::size_t i, std::uint32_t v, bool is_new) {
        if (is_new) {
          sums.push_back(points[i]);
          counts.push_back(1);
        } else {
          sums[v] += points[i];
          ++counts[v];
        }
      },
      [&] {
        sums.clear();
        counts.clear();
      });
  for (std::size_t v = 0; v < sums.size(); ++v) sums[v] /= static_cast<double>(counts[v]);
  return sums;
}

PointCloud voxelDownsample(const PointCloud& cloud, double voxel_size_m) {
  const std::size_t n = cloud.size();
  const auto check_size = [n](std::size_t m, const char* name) {
    if (m != 0 && m != n) throw std::invalid_argument(std::string("voxelDownsample: attribute '") + name + "' size");
  };
  check_size(cloud.intensity.size(), "intensity");
  check_size(cloud.line.size(), "line");
  check_size(cloud.label.size(), "label");

  PointCloud out;
  std::vector<std::uint32_t> counts;
  std::vector<double> intensity_sums;
  forEachVoxel(
      cloud.points, voxel_size_m,
      [&](std::size_t i, std::uint32_t v, bool is_new) {
        if (is_new) {
          out.points.push_back(cloud.points[i]);
          counts.push_back(1);
          if (cloud.hasIntensity()) intensity_sums.push_back(cloud.intensity[i]);
          if (cloud.hasLine()) out.line.push_back(cloud.line[i]);
          if (cloud.hasLabel()) out.label.push_back(cloud.label[i]);
          return;
        }
        out.points[v] += cloud.points[i];
        ++counts[v];
        if (cloud.hasIntensity()) intensity_sums[v] += cloud.intensity[i];
        if (cloud.hasLabel() && out.label[v] != cloud.label[i]) out.label[v] = PointLabel::Unknown;
      },
      [&] {
        out = PointCloud{};
        counts.clear();
        intensity_sums.clear();
      });
  for (std::size_t v = 0; v < out.points.size(); ++v) out.points[v] /= static_cast<double>(counts[v]);
  if (cloud.hasIntensity()) {
    out.intensity.resize(out.points.size());
    for (std::size_t v = 0; v < out.points.size(); ++v)
      out.intensity[v] = static_cast<float>(intensity_sums[v] / counts[v]);
  }
  return out;
}

}  // namespace tilam

namespace tilam {

struct VoxelMap::Impl {
  struct CellKey {
    std::int64_t x, y;
    bool operator==(const CellKey& o) const { return x == o.x && y == o.y; }
  };
  struct CellHash {
    std::size_t operator()(const CellKey& k) const {
      return static_cast<std::size_t>(mix(static_cast<std::uint64_t>(k.x) ^ mix(static_cast<std::uint64_t>(k.y))));
    }
  };

  double voxel_m = 0.0;
  double inv = 0.0;
  double cell_m = 0.0;
  VoxelTable<WideKey> table{512};
  std::vector<Eigen::Vector3d> sums;
  std::vector<std::uint32_t> counts;
  std::vector<double> intensity_sums;
  std::vector<std::int32_t> line;
  std::vector<PointLabel> label;
  bool started = false;  // the first cloud fixed which attributes are kept
  bool has_intensity = false, has_line = false, has_label = false;
  std::unordered_map<CellKey, std::vector<std::uint32_t>, CellHash> cells;

  CellKey cellOf(const Eigen::Vector3d& p) const {
    return CellKey{static_cast<std::int64_t>(std::floor(p.x() / cell_m)),
                   static_cast<std::int64_t>(std::floor(p.y() / cell_m))};
  }

  // The voxels listed in `ids` (ascending), with their attributes.
  PointCloud select(const std::vector<std::uint32_t>& ids) const {
    PointCloud out;
    out.points.reserve(ids.size());
    for (std::uint32_t v : ids) {
      out.points.push_back(sums[v] / static_cast<double>(counts[v]));
      if (has_intensity) out.intensity.push_back(static_cast<float>(intensity_sums[v] / counts[v]));
      if (has_line) out.line.push_back(line[v]);
      if (has_label) out.label.push_back(label[v]);
    }
    return out;
  }
};

VoxelMap::VoxelMap(double voxel_size_m, double cell_size_m) : impl_(std::make_unique<Impl>()) {
  if (!(voxel_size_m > 0.0) || !std::isfinite(voxel_size_m))
    throw std::invalid_argument("VoxelMap: voxel_size_m must be > 0 and finite");
  if (!(cell_size_m > voxel_size_m) || !std::isfinite(cell_size_m))
    throw std::invalid_argument("VoxelMap: cell_size_m must be finite and larger than voxel_size_m");
  impl_->voxel_m = voxel_size_m;
  impl_->inv = 1.0 / voxel_size_m;
  impl_->cell_m = cell_size_m;
}

VoxelMap::VoxelMap(const VoxelMap& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
VoxelMap& VoxelMap::operator=(const VoxelMap& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
VoxelMap::VoxelMap(VoxelMap&&) noexcept = default;
VoxelMap& VoxelMap::operator=(VoxelMap&&) noexcept = default;
VoxelMap::~VoxelMap() = default;

void VoxelMap::add(const PointCloud& cloud) {
  Impl& m = *impl_;
  const std::size_t n = cloud.size();
  const auto check_size = [n](std::size_t size, const char* name) {
    if (size != 0 && size != n)
      throw std::invalid_argument(std::string("VoxelMap::add: attribute '") + name + "' size");
  };
  check_size(cloud.intensity.size(), "intensity");
  check_size(cloud.line.size(), "line");
  check_size(cloud.label.size(), "label");
  if (n == 0) return;
  if (m.started && m.has_line && !cloud.hasLine())
    throw std::invalid_argument("VoxelMap::add: the map keeps line, the cloud has none");
  if (m.started && m.has_label && !cloud.hasLabel())
    throw std::invalid_argument("VoxelMap::add: the map keeps label, the cloud has none");
  // Check every point before changing anything, so that a bad cloud leaves the map as it was.
  for (std::size_t i = 0; i < n; ++i) {
    bool ok = true;
    (void)wideKey(cloud.points[i], m.inv, ok);
    if (!ok) throwBadPoint(i);
  }
  if (!m.started) {
    m.started = true;
    m.has_intensity = cloud.hasIntensity();
    m.has_line = cloud.hasLine();
    m.has_label = cloud.hasLabel();
  } else if (m.has_intensity && !cloud.hasIntensity()) {
    m.has_intensity = false;
    m.intensity_sums.clear();
    m.intensity_sums.shrink_to_fit();
  }
  for (std::size_t i = 0; i < n; ++i) {
    bool ok = true;
    const Eigen::Vector3d& p = cloud.points[i];
    const auto [v, is_new] = m.table.insert(wideKey(p, m.inv, ok));
    if (is_new) {
      m.sums.push_back(p);
      m.counts.push_back(1);
      if (m.has_intensity) m.intensity_sums.push_back(cloud.intensity[i]);
      if (m.has_line) m.line.push_back(cloud.line[i]);
      if (m.has_label) m.label.push_back(cloud.label[i]);
      m.cells[m.cellOf(p)].push_back(v);
      continue;
    }
    m.sums[v] += p;
    ++m.counts[v];
    if (m.has_intensity) m.intensity_sums[v] += cloud.intensity[i];
    if (m.has_label && m.label[v] != cloud.label[i]) m.label[v] = PointLabel::Unknown;
  }
}

std::size_t VoxelMap::size() const { return impl_->sums.size(); }
double VoxelMap::voxelSize() const { return impl_->voxel_m; }

PointCloud VoxelMap::cloud() const {
  std::vector<std::uint32_t> all(impl_->sums.size());
  for (std::uint32_t v = 0; v < all.size(); ++v) all[v] = v;
  return impl_->select(all);
}

PointCloud VoxelMap::cloudNear(const Eigen::Vector2d& centre_xy, double radius_m) const {
  const Impl& m = *impl_;
  if (!(radius_m >= 0.0) || !centre_xy.allFinite())
    throw std::invalid_argument("VoxelMap::cloudNear: radius_m must be >= 0 and the centre finite");
  // A voxel is filed under the cell of its first point; its centroid stays inside the voxel, so less than
  // sqrt(2) voxel edges away from that point horizontally.
  const double reach = radius_m + 2.0 * m.voxel_m;
  const std::int64_t x0 = static_cast<std::int64_t>(std::floor((centre_xy.x() - reach) / m.cell_m));
  const std::int64_t x1 = static_cast<std::int64_t>(std::floor((centre_xy.x() + reach) / m.cell_m));
  const std::int64_t y0 = static_cast<std::int64_t>(std::floor((centre_xy.y() - reach) / m.cell_m));
  const std::int64_t y1 = static_cast<std::int64_t>(std::floor((centre_xy.y() + reach) / m.cell_m));
  std::vector<std::uint32_t> ids;
  const double r2 = radius_m * radius_m;
  for (std::int64_t cx = x0; cx <= x1; ++cx) {
    for (std::int64_t cy = y0; cy <= y1; ++cy) {
      const auto it = m.cells.find(Impl::CellKey{cx, cy});
      if (it == m.cells.end()) continue;
      for (std::uint32_t v : it->second) {
        const Eigen::Vector2d c = m.sums[v].head<2>() / static_cast<double>(m.counts[v]);
        if ((c - centre_xy).squaredNorm() <= r2) ids.push_back(v);
      }
    }
  }
  std::sort(ids.begin(), ids.end());
  return m.select(ids);
}

}  // namespace tilam

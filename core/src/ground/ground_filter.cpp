// Ground separation along scan lines and pseudo scan lines (paper eq. 4-5, docs/method.md §Ground separation).
#include "tilam/core/ground/ground_filter.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fast_angle.h"

namespace tilam {
namespace {

using core_detail::azimuthRad;

std::string fieldError(const char* field, double value, const char* expected) {
  std::ostringstream s;
  s << "ground filter settings: " << field << " = " << value << ", expected " << expected;
  return s.str();
}

/// A point of a line, relative to the sensor (floats: 20 bytes, so that a line is one compact array; relative to
/// the sensor, a float keeps 1 mm out to 10 km, even for a georeferenced cloud).
struct Entry {
  float range;  // horizontal distance from the sensor
  std::uint32_t index;
  float x, y, z;
};

/// Points farther than this from the sensor along any axis are NonGround and are not put on a line: no range
/// sensor reaches 100 km, and within it the floats of Entry keep 8 mm.
constexpr double kFarthest_m = 1e5;
constexpr std::int32_t kFar = -2;  // bucket of such a point

struct Vec3 {
  double x, y, z;
};

double horizontalDistance2(const Vec3& a, const Entry& b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return dx * dx + dy * dy;
}

/// Walks one line, entries [begin, end) sorted outward, and labels its ground points Ground (`labels` holds
/// NonGround for all of them before). `history` is scratch space: the accepted ground points, the seed first.
void walkLine(const Entry* begin, const Entry* end, const Vec3& seed, const GroundFilterSettings& s,
              std::vector<Vec3>& history, std::vector<PointLabel>& labels) {
  const double min_run2 = s.min_run_m * s.min_run_m;
  const double limit_slope2 = s.limit_slope * s.limit_slope;
  const double gradient_run2 = s.gradient_run_m * s.gradient_run_m;
  history.clear();
  history.push_back(seed);
  std::size_t anchor = 0;  // history[anchor]: the slope reference r
  std::size_t base = 0;    // history[base]: start of the gradient baseline ending at g
  double gradient = 0.0;   // rise over run of the accepted ground along the line, clamped to +-limit_slope
  for (const Entry* p = begin; p != end; ++p) {
    // r: the last accepted point still at least min_run_m away (the line runs outward: r only advances).
    while (anchor + 1 < history.size() && horizontalDistance2(history[anchor + 1], *p) >= min_run2) ++anchor;
    const Vec3& r = history[anchor];
    // Eq. 5: |z_i - z_r| <= limit_slope * max(run, min_run_m), squared.
    const double rise_r = p->z - r.z;
    if (rise_r * rise_r > limit_slope2 * std::max(horizontalDistance2(r, *p), min_run2)) continue;
    // Eq. 4: |z_i - z_g| <= limit_dz_m, or within limit_dz_m of g carried along the ground's gradient, or
    // between the two: after an occlusion the ground ahead has kept climbing (docs/method.md §Ground separation).
    const Vec3& g = history.back();
    const double step = p->z - g.z;
    if (std::abs(step) > s.limit_dz_m) {
      const double carried = gradient * std::sqrt(horizontalDistance2(g, *p));
      if (step > std::max(carried, 0.0) + s.limit_dz_m || step < std::min(carried, 0.0) - s.limit_dz_m) continue;
    }
    labels[p->index] = PointLabel::Ground;
    history.push_back({p->x, p->y, p->z});
    while (base + 1 < history.size() && horizontalDistance2(history[base + 1], *p) >= gradient_run2) ++base;
    const double baseline2 = horizontalDistance2(history[base], *p);
    if (baseline2 >= gradient_run2 && baseline2 > 0.0)
      gradient = std::clamp((p->z - history[base].z) / std::sqrt(baseline2), -s.limit_slope, s.limit_slope);
  }
}

/// Orders the entries of a bucket by range: a stable LSD radix sort on the bits of the float range (monotonic for
/// non-negative floats), 8 bits per pass, passes whose byte is the same for all entries skipped. Stable, so
/// ties keep the bucket's order, the input order: deterministic. Linear where std::sort was a third of the
/// filter's time; short buckets get an insertion sort.
class RangeSorter {
 public:
  /// Positions 0..m-1 of entries[0..m) in increasing range; valid until the next call.
  const std::vector<std::uint32_t>& sort(const Entry* entries, std::size_t m) {
    keys_.resize(m);
    order_.resize(m);
    std::uint32_t all_and = 0xffffffffu, all_or = 0;
    for (std::size_t k = 0; k < m; ++k) {
      std::memcpy(&keys_[k], &entries[k].range, sizeof keys_[k]);
      order_[k] = static_cast<std::uint32_t>(k);
      all_and &= keys_[k];
      all_or |= keys_[k];
    }
    if (m <= kInsertionSortMax) {  // stable too
      for (std::size_t k = 1; k < m; ++k) {
        const std::uint32_t key = keys_[k], position = order_[k];
        std::size_t j = k;
        for (; j > 0 && keys_[j - 1] > key; --j) {
          keys_[j] = keys_[j - 1];
          order_[j] = order_[j - 1];
        }
        keys_[j] = key;
        order_[j] = position;
      }
      return order_;
    }
    spare_keys_.resize(m);
    spare_order_.resize(m);
    for (int shift = 0; shift < 32; shift += 8) {
      if ((((all_and ^ all_or) >> shift) & 0xffu) == 0) continue;  // the same byte everywhere
      std::uint32_t count[257] = {};
      for (std::size_t k = 0; k < m; ++k) ++count[((keys_[k] >> shift) & 0xffu) + 1];
      for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
      for (std::size_t k = 0; k < m; ++k) {
        const std::uint32_t slot = count[(keys_[k] >> shift) & 0xffu]++;
        spare_keys_[slot] = keys_[k];
        spare_order_[slot] = order_[k];
      }
      keys_.swap(spare_keys_);
      order_.swap(spare_order_);
    }
    return order_;
  }

 private:
  static constexpr std::size_t kInsertionSortMax = 32;  // below this, four counting passes cost more
  std::vector<std::uint32_t> keys_, order_, spare_keys_, spare_order_;
};

/// Bucket of every point: its scan line (ids ranked when sparse), -1 for line < 0. Returns the bucket count.
std::size_t lineBuckets(const PointCloud& cloud, std::vector<std::int32_t>& bucket) {
  std::int32_t max_line = -1;
  for (const std::int32_t l : cloud.line) max_line = std::max(max_line, l);
  bucket = cloud.line;
  const auto num_ids = static_cast<std::size_t>(static_cast<std::int64_t>(max_line) + 1);
  if (num_ids <= 4 * cloud.size() + 1024) return num_ids;
  // Sparse line ids: rank them first, so that the counting sort stays O(n).
  std::vector<std::int32_t> ids;
  for (const std::int32_t l : cloud.line)
    if (l >= 0) ids.push_back(l);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  for (std::int32_t& b : bucket)
    if (b >= 0) b = static_cast<std::int32_t>(std::lower_bound(ids.begin(), ids.end(), b) - ids.begin());
  return ids.size();
}

}  // namespace

Status GroundFilterSettings::validate() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(limit_dz_m)) return Error(fieldError("limit_dz_m", limit_dz_m, "> 0"));
  if (!positive(limit_slope)) return Error(fieldError("limit_slope", limit_slope, "> 0"));
  if (!(std::isfinite(min_run_m) && min_run_m >= 0.0)) return Error(fieldError("min_run_m", min_run_m, ">= 0"));
  if (!positive(gradient_run_m)) return Error(fieldError("gradient_run_m", gradient_run_m, "> 0"));
  if (!(std::isfinite(pseudo_line_bin_deg) && pseudo_line_bin_deg >= 0.01 && pseudo_line_bin_deg <= 90.0))
    return Error(fieldError("pseudo_line_bin_deg", pseudo_line_bin_deg, "in [0.01, 90]"));
  return Status::ok();
}

Result<std::vector<PointLabel>> classifyGround(const PointCloud& cloud, const Eigen::Vector3d& sensor_W,
                                               const Eigen::Vector3d& ground_seed_W,
                                               const GroundFilterSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (auto s = cloud.validate(); !s) return s.error().withContext("ground filter");
  if (!sensor_W.allFinite()) return Error("ground filter: the sensor position is not finite");
  if (!ground_seed_W.allFinite()) return Error("ground filter: the ground seed is not finite");
  const std::size_t n = cloud.size();
  if (n > std::numeric_limits<std::uint32_t>::max())
    return Error("ground filter: " + std::to_string(n) + " points, at most 2^32 - 1 are supported");

  // Buckets: the scan lines first (ids 0 .. num_lines - 1), then the azimuth bins around the sensor for the
  // points without a line.
  std::vector<std::int32_t> bucket;
  const bool with_lines = settings.use_scan_lines && cloud.hasLine();
  const std::size_t num_lines = with_lines ? lineBuckets(cloud, bucket) : 0;
  if (!with_lines) bucket.assign(n, -1);
  const double bin_rad = settings.pseudo_line_bin_deg * M_PI / 180.0;
  const auto num_bins = static_cast<std::int64_t>(std::ceil(2.0 * M_PI / bin_rad));
  const std::size_t num_buckets = num_lines + static_cast<std::size_t>(num_bins);
  std::vector<std::uint32_t> offset(num_buckets + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = cloud.points[i] - sensor_W;
    if (!(d.cwiseAbs().maxCoeff() <= kFarthest_m)) {  // NaN-safe: an overflowed difference is far too
      bucket[i] = kFar;
      continue;
    }
    if (bucket[i] < 0) {
      const auto bin = std::min(static_cast<std::int64_t>(azimuthRad(d.y(), d.x()) / bin_rad), num_bins - 1);
      bucket[i] = static_cast<std::int32_t>(num_lines + static_cast<std::size_t>(bin));
    }
    ++offset[static_cast<std::size_t>(bucket[i]) + 1];
  }
  for (std::size_t b = 0; b < num_buckets; ++b) offset[b + 1] += offset[b];

  // One sequential pass scatters the points into their buckets (a counting sort), then each bucket is sorted
  // by range (ties by index: deterministic) and walked. Far points stay NonGround.
  std::vector<Entry> entries(offset.back());
  std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (bucket[i] == kFar) continue;
    const Eigen::Vector3d d = cloud.points[i] - sensor_W;
    entries[fill[static_cast<std::size_t>(bucket[i])]++] = {
        static_cast<float>(std::sqrt(d.x() * d.x() + d.y() * d.y())), static_cast<std::uint32_t>(i),
        static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z())};
  }
  const Eigen::Vector3d seed = ground_seed_W - sensor_W;
  std::vector<PointLabel> labels(n, PointLabel::NonGround);
  std::vector<Vec3> history;
  RangeSorter sorter;
  std::vector<Entry> line;
  for (std::size_t b = 0; b < num_buckets; ++b) {
    const Entry* bucket_entries = entries.data() + offset[b];
    const std::size_t m = offset[b + 1] - offset[b];
    const std::vector<std::uint32_t>& order = sorter.sort(bucket_entries, m);
    line.resize(m);
    for (std::size_t k = 0; k < m; ++k) line[k] = bucket_entries[order[k]];
    walkLine(line.data(), line.data() + m, {seed.x(), seed.y(), seed.z()}, settings, history, labels);
  }
  return labels;
}

Result<std::vector<PointLabel>> classifyGroundInSensorFrame(const PointCloud& cloud_S, double sensor_height_m,
                                                            const GroundFilterSettings& settings) {
  if (!(std::isfinite(sensor_height_m) && sensor_height_m >= 0.0))
    return Error("ground filter: sensor height " + std::to_string(sensor_height_m) + " m, expected finite and >= 0");
  return classifyGround(cloud_S, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, -sensor_height_m), settings);
}

Result<double> estimateSensorHeight(const PointCloud& cloud_S) {
  constexpr double kMinRange_m = 3.0, kMaxRange_m = 25.0, kLayer_m = 0.1, kDeepest_m = 25.0;
  const auto inAnnulus = [&](const Eigen::Vector3d& p) {
    const double r2 = p.x() * p.x() + p.y() * p.y();
    return p.allFinite() && r2 >= kMinRange_m * kMinRange_m && r2 <= kMaxRange_m * kMaxRange_m;
  };
  const auto num_layers = static_cast<std::size_t>(kDeepest_m / kLayer_m);
  std::vector<std::size_t> count(num_layers, 0);
  for (const Eigen::Vector3d& p : cloud_S.points) {
    // Only depths in (0, kDeepest_m) become a layer index: -8e32 m (a corrupt record) converted to size_t
    // would be undefined, and in practice wrapped to layer 0.
    if (!inAnnulus(p) || !(p.z() < 0.0 && p.z() > -kDeepest_m)) continue;
    const auto layer = static_cast<std::size_t>(-p.z() / kLayer_m);
    if (layer < num_layers) ++count[layer];
  }
  const auto best = std::max_element(count.begin(), count.end());
  if (*best == 0)
    return Error(
        "sensor height: no point lies below the sensor within 3-25 m horizontally and 25 m vertically; "
        "give the height");
  const double centre = -(static_cast<double>(best - count.begin()) + 0.5) * kLayer_m;
  std::vector<double> z;
  for (const Eigen::Vector3d& p : cloud_S.points)
    if (inAnnulus(p) && std::abs(p.z() - centre) <= 1.5 * kLayer_m) z.push_back(p.z());
  // Not empty: the *best points of the best layer lie within half a layer of its centre.
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  return -z[z.size() / 2];
}

GroundScore scoreGround(const std::vector<PointLabel>& predicted, const std::vector<PointLabel>& truth) {
  if (predicted.size() != truth.size())
    throw std::invalid_argument("scoreGround: " + std::to_string(predicted.size()) + " predicted labels for " +
                                std::to_string(truth.size()) + " true ones");
  GroundScore s;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] == PointLabel::Unknown) continue;
    const bool p = predicted[i] == PointLabel::Ground, t = truth[i] == PointLabel::Ground;
    if (p && t) ++s.true_positive;
    if (p && !t) ++s.false_positive;
    if (!p && t) ++s.false_negative;
    if (!p && !t) ++s.true_negative;
  }
  s.scored = s.true_positive + s.false_positive + s.false_negative + s.true_negative;
  const auto ratio = [](std::size_t a, std::size_t b) {
    return b == 0 ? 1.0 : static_cast<double>(a) / static_cast<double>(b);
  };
  s.precision = ratio(s.true_positive, s.true_positive + s.false_positive);
  s.recall = ratio(s.true_positive, s.true_positive + s.false_negative);
  s.f1 = s.precision + s.recall > 0.0 ? 2.0 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
  return s;
}

}  // namespace tilam

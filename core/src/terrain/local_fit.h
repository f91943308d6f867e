#pragma once
// Internal: x-y buckets of points for radius queries, and the robust kernel-weighted local plane or quadratic
// fit shared by the surface model (node heights) and the paper model (corner heights). Not part of the API.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace tilam::terrain_detail {

/// Points bucketed on a dense square x-y grid over their bounding box (CSR layout). Immutable; thread-safe.
class PointBuckets {
 public:
  /// `points` must outlive the buckets. Buckets are min_bucket_size_m wide, or wider when more than
  /// max_buckets would be needed (a stray point far away makes buckets coarse, not memory huge).
  PointBuckets(const std::vector<Eigen::Vector3d>& points, double min_bucket_size_m,
               std::size_t max_buckets = std::size_t{1} << 22);

  /// Appends (x - c.x, y - c.y, z) of every point with horizontal distance <= radius_m from c to `out`.
  void gather(const Eigen::Vector2d& c, double radius_m, std::vector<Eigen::Vector3d>& out) const;
  /// Horizontal distance from c to the nearest point, if that is <= radius_m; +infinity otherwise.
  double nearestWithin(const Eigen::Vector2d& c, double radius_m) const;

 private:
  // Calls f(point) for the points of every bucket that meets the square of half side radius_m around c.
  template <class F>
  void forEachCandidate(const Eigen::Vector2d& c, double radius_m, F&& f) const;

  const std::vector<Eigen::Vector3d>& points_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double size_m_ = 1.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // bucket b holds order_[start_[b] .. start_[b + 1])
  std::vector<std::uint32_t> order_;  // point indices, grouped by bucket, ascending within one
};

struct LocalFitOptions {
  double radius_m = 0.5;
  std::size_t min_points = 8;
  double min_spread_m = 0.075;  ///< smallest weighted standard deviation of the positions, any direction
  int robust_iterations = 2;
  double robust_scale_floor_m = 0.003;
  bool quadratic = false;  ///< fit z = a + b u + c v + d u² + e uv + f v² instead of the plane
};

/// The fit's value and gradient at its centre c (z = height + gradient . (x - c) + ...).
struct LocalFit {
  enum class Outcome { Ok, TooFewPoints, Degenerate };
  Outcome outcome = Outcome::TooFewPoints;
  std::size_t count = 0;  ///< points within the radius (set for every outcome)
  double height_m = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
  double rms_m = 0.0;            ///< weighted RMS of the residuals (kernel x robust weights)
  double height_sigma_m = 0.0;   ///< standard error of height_m (sandwich estimate)
  double slope_sigma_rad = 0.0;  ///< standard error of the gradient, RMS over the two axes
  bool ok() const noexcept { return outcome == Outcome::Ok; }
};

/// Scratch buffers of fitLocal (one per thread).
struct LocalFitScratch {
  std::vector<double> weight, kernel, residual, sorted;
};

/// Fits the plane (or quadratic) to the points of `local` (coordinates relative to the centre, as
/// PointBuckets::gather gives them) within options.radius_m: kernel weights (1 - r²/R²)², a robust start from
/// the median height, then options.robust_iterations passes of Tukey's biweight (c = 4.685 s,
/// s = max(1.4826 median |r|, robust_scale_floor_m)). Degenerate: the spread or (quadratic) the moment matrix
/// is too small, or every weight is 0.
LocalFit fitLocal(const std::vector<Eigen::Vector3d>& local, const LocalFitOptions& options, LocalFitScratch& scratch);

}  // namespace tilam::terrain_detail

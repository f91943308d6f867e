#include "local_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace tilam::terrain_detail {
namespace {

// Tukey's biweight constant: 95 % efficiency under Gaussian noise.
constexpr double kTukeyC = 4.685;
// Median absolute deviation to the standard deviation of a Gaussian.
constexpr double kMadToSigma = 1.4826;

}  // namespace

PointBuckets::PointBuckets(const std::vector<Eigen::Vector3d>& points, double min_bucket_size_m,
                           std::size_t max_buckets)
    : points_(points), size_m_(min_bucket_size_m) {
  if (points.empty()) return;
  Eigen::Vector2d lo = points.front().head<2>(), hi = lo;
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  origin_ = lo;
  const Eigen::Vector2d extent = hi - lo;
  // Grow the buckets until (extent / size + 1)² fits max_buckets.
  const double needed = std::sqrt((extent.x() + size_m_) * (extent.y() + size_m_) / static_cast<double>(max_buckets));
  size_m_ = std::max(size_m_, needed);
  while ((std::floor(extent.x() / size_m_) + 1.0) * (std::floor(extent.y() / size_m_) + 1.0) >
         static_cast<double>(max_buckets))
    size_m_ *= 1.25;
  nx_ = static_cast<std::int64_t>(std::floor(extent.x() / size_m_)) + 1;
  ny_ = static_cast<std::int64_t>(std::floor(extent.y() / size_m_)) + 1;
  std::vector<std::uint32_t> bucket(points.size());
  start_.assign(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto ix = std::min<std::int64_t>(static_cast<std::int64_t>((points[i].x() - lo.x()) / size_m_), nx_ - 1);
    const auto iy = std::min<std::int64_t>(static_cast<std::int64_t>((points[i].y() - lo.y()) / size_m_), ny_ - 1);
    bucket[i] = static_cast<std::uint32_t>(iy * nx_ + ix);
    ++start_[bucket[i] + 1];
  }
  for (std::size_t b = 1; b < start_.size(); ++b) start_[b] += start_[b - 1];
  order_.resize(points.size());
  std::vector<std::uint32_t> next(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) order_[next[bucket[i]]++] = static_cast<std::uint32_t>(i);
}

template <class F>
void PointBuckets::forEachCandidate(const Eigen::Vector2d& c, double radius_m, F&& f) const {
  if (order_.empty()) return;
  // Bucket index ranges in double first: a query far outside must not overflow.
  const auto range = [&](double centre, double origin, std::int64_t n, std::int64_t& first, std::int64_t& last) {
    const double a = std::floor((centre - radius_m - origin) / size_m_);
    const double b = std::floor((centre + radius_m - origin) / size_m_);
    if (!(b >= 0.0 && a <= static_cast<double>(n - 1))) return false;
    first = static_cast<std::int64_t>(std::max(a, 0.0));
    last = static_cast<std::int64_t>(std::min(b, static_cast<double>(n - 1)));
    return true;
  };
  std::int64_t x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  if (!range(c.x(), origin_.x(), nx_, x0, x1) || !range(c.y(), origin_.y(), ny_, y0, y1)) return;
  for (std::int64_t iy = y0; iy <= y1; ++iy) {
    const std::size_t row = static_cast<std::size_t>(iy * nx_);
    for (std::uint32_t k = start_[row + static_cast<std::size_t>(x0)];
         k < start_[row + static_cast<std::size_t>(x1) + 1]; ++k)
      f(points_[order_[k]]);
  }
}

void PointBuckets::gather(const Eigen::Vector2d& c, double radius_m, std::vector<Eigen::Vector3d>& out) const {
  const double r2 = radius_m * radius_m;
  forEachCandidate(c, radius_m, [&](const Eigen::Vector3d& p) {
    const double dx = p.x() - c.x(), dy = p.y() - c.y();
    if (dx * dx + dy * dy <= r2) out.emplace_back(dx, dy, p.z());
  });
}

double PointBuckets::nearestWithin(const Eigen::Vector2d& c, double radius_m) const {
  double best2 = radius_m * radius_m;
  bool found = false;
  forEachCandidate(c, radius_m, [&](const Eigen::Vector3d& p) {
    const double d2 = (p.head<2>() - c).squaredNorm();
    if (d2 <= best2) {
      best2 = d2;
      found = true;
    }
  });
  return found ? std::sqrt(best2) : std::numeric_limits<double>::infinity();
}

namespace {

// The fit with P basis functions of (u, v) = (dx, dy) / R: P = 3 for the plane (1, u, v), P = 6 for the
// quadratic (1, u, v, u², uv, v²).
template <int P>
Eigen::Matrix<double, P, 1> basis(double u, double v) {
  Eigen::Matrix<double, P, 1> phi;
  if constexpr (P == 3) {
    phi << 1.0, u, v;
  } else {
    phi << 1.0, u, v, u * u, u * v, v * v;
  }
  return phi;
}

// Smallest eigenvalue of (sum w phi phi^T) / sum w below which a quadratic fit is rank-deficient (points on two
// parallel lines fix u² or v² no better than the intercept).
constexpr double kMinQuadraticEigenvalue = 1e-4;

template <int P>
LocalFit fitPolynomial(const std::vector<Eigen::Vector3d>& local, const LocalFitOptions& options,
                       LocalFitScratch& scratch) {
  using Vector = Eigen::Matrix<double, P, 1>;
  using Matrix = Eigen::Matrix<double, P, P>;
  LocalFit fit;
  const double R = options.radius_m, R2 = R * R, inv_R = 1.0 / R;
  const std::size_t n = local.size();
  scratch.kernel.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double r2 = local[k].x() * local[k].x() + local[k].y() * local[k].y();
    if (r2 <= R2) {
      const double q = 1.0 - r2 / R2;
      scratch.kernel[k] = q * q;
      ++fit.count;
    }
  }
  if (fit.count < std::max<std::size_t>(options.min_points, P)) return fit;
  scratch.weight = scratch.kernel;
  scratch.residual.assign(n, 0.0);

  // Median over the points inside the kernel (unweighted), of |values| or of values.
  const auto median = [&](const std::vector<double>& values, bool absolute) {
    scratch.sorted.clear();
    for (std::size_t k = 0; k < n; ++k)
      if (scratch.kernel[k] > 0.0) scratch.sorted.push_back(absolute ? std::abs(values[k]) : values[k]);
    const auto mid = scratch.sorted.begin() + static_cast<std::ptrdiff_t>(scratch.sorted.size() / 2);
    std::nth_element(scratch.sorted.begin(), mid, scratch.sorted.end());
    return *mid;
  };
  // Tukey's weights of the current residuals with a MAD scale, times the kernel.
  const auto reweight = [&] {
    const double scale = std::max(kMadToSigma * median(scratch.residual, true), options.robust_scale_floor_m);
    const double c = kTukeyC * scale;
    for (std::size_t k = 0; k < n; ++k) {
      const double u = scratch.residual[k] / c;
      scratch.weight[k] = std::abs(u) < 1.0 ? scratch.kernel[k] * (1.0 - u * u) * (1.0 - u * u) : 0.0;
    }
  };
  // Heights relative to the median: no cancellation with large z, and the robust start below.
  for (std::size_t k = 0; k < n; ++k) scratch.residual[k] = local[k].z();
  const double z_ref = median(scratch.residual, false);
  if (options.robust_iterations > 0) {
    // Robust start: residuals from the median height. A least-squares start would be dragged up by a trunk's
    // foot (a dense cluster near the centre, where the kernel weighs most) far enough to hide it in the scale.
    for (std::size_t k = 0; k < n; ++k) scratch.residual[k] = local[k].z() - z_ref;
    reweight();
  }

  Vector beta = Vector::Zero();
  Matrix N = Matrix::Zero();
  double sum_w = 0.0;
  const double min_spread = options.min_spread_m;
  for (int pass = 0;; ++pass) {
    // The spread of the weighted positions: the smallest eigenvalue of their 2 x 2 covariance.
    sum_w = 0.0;
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      const double w = scratch.weight[k];
      if (w <= 0.0) continue;
      sum_w += w;
      m += w * local[k].head<2>();
    }
    if (!(sum_w > 0.0)) {
      fit.outcome = LocalFit::Outcome::Degenerate;
      return fit;
    }
    m /= sum_w;
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    N.setZero();
    Vector rhs = Vector::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      const double w = scratch.weight[k];
      if (w <= 0.0) continue;
      const Eigen::Vector2d d = local[k].head<2>() - m;
      C += w * d * d.transpose();
      const Vector phi = basis<P>(local[k].x() * inv_R, local[k].y() * inv_R);
      N += w * phi * phi.transpose();
      rhs += w * phi * (local[k].z() - z_ref);
    }
    C /= sum_w;
    const double half_trace = 0.5 * (C(0, 0) + C(1, 1));
    const double half_diff = 0.5 * (C(0, 0) - C(1, 1));
    const double lambda_min = half_trace - std::sqrt(half_diff * half_diff + C(0, 1) * C(0, 1));
    if (!(lambda_min >= min_spread * min_spread)) {
      fit.outcome = LocalFit::Outcome::Degenerate;
      return fit;
    }
    if constexpr (P > 3) {
      Eigen::SelfAdjointEigenSolver<Matrix> eig(N / sum_w, Eigen::EigenvaluesOnly);
      if (!(eig.eigenvalues()[0] >= kMinQuadraticEigenvalue)) {
        fit.outcome = LocalFit::Outcome::Degenerate;
        return fit;
      }
    }
    beta = N.ldlt().solve(rhs);
    for (std::size_t k = 0; k < n; ++k)
      scratch.residual[k] = local[k].z() - z_ref - beta.dot(basis<P>(local[k].x() * inv_R, local[k].y() * inv_R));
    if (pass >= options.robust_iterations) break;
    reweight();
  }

  // Sandwich covariance of the coefficients: N^-1 (sum w² r² phi phi^T) N^-1, with the small-sample factor
  // n / (n - P).
  Matrix meat = Matrix::Zero();
  double sum_wr2 = 0.0;
  std::size_t used = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double w = scratch.weight[k];
    if (w <= 0.0) continue;
    ++used;
    const double r = scratch.residual[k];
    sum_wr2 += w * r * r;
    const Vector phi = basis<P>(local[k].x() * inv_R, local[k].y() * inv_R);
    meat += (w * w * r * r) * phi * phi.transpose();
  }
  const Matrix N_inv = N.inverse();
  const double small_sample =
      used > static_cast<std::size_t>(P) ? static_cast<double>(used) / static_cast<double>(used - P) : 1.0;
  const Matrix cov = small_sample * N_inv * meat * N_inv;

  fit.outcome = LocalFit::Outcome::Ok;
  fit.height_m = z_ref + beta[0];
  fit.gradient = Eigen::Vector2d(beta[1], beta[2]) * inv_R;
  fit.rms_m = std::sqrt(sum_wr2 / sum_w);
  fit.height_sigma_m = std::sqrt(std::max(0.0, cov(0, 0)));
  fit.slope_sigma_rad = std::sqrt(std::max(0.0, 0.5 * (cov(1, 1) + cov(2, 2)))) * inv_R;
  return fit;
}

}  // namespace

LocalFit fitLocal(const std::vector<Eigen::Vector3d>& local, const LocalFitOptions& options, LocalFitScratch& scratch) {
  return options.quadratic ? fitPolynomial<6>(local, options, scratch) : fitPolynomial<3>(local, options, scratch);
}

}  // namespace tilam::terrain_detail

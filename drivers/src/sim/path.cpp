#include "tilam/drivers/sim/path.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tilam::sim {
namespace {

constexpr double kNodeSpacing_m = 0.05;

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kGaussX[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
constexpr double kGaussW[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};

}  // namespace

PlannedPath::PlannedPath(double length_m, double start_heading_rad, double turn_rad, const Eigen::Vector2d& start_W)
    : length_m_(length_m), start_heading_rad_(start_heading_rad), turn_rad_(turn_rad) {
  if (!std::isfinite(length_m) || !(length_m > 0.0) || !std::isfinite(start_heading_rad) || !std::isfinite(turn_rad) ||
      !(std::abs(turn_rad) < M_PI / 2) || !start_W.allFinite())
    throw std::invalid_argument("PlannedPath: needs a positive length, |turn| < 90 deg and finite values");
  const int cells = std::max(1, static_cast<int>(std::ceil(length_m / kNodeSpacing_m)));
  node_spacing_m_ = length_m / cells;
  nodes_.reserve(cells + 1);
  nodes_.push_back(start_W);
  for (int i = 0; i < cells; ++i)
    nodes_.push_back(nodes_.back() + integrate(i * node_spacing_m_, (i + 1) * node_spacing_m_));
}

double PlannedPath::heading(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length_m_);
  return start_heading_rad_ + turn_rad_ * std::sin(2.0 * M_PI * s / length_m_);
}

double PlannedPath::curvature(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length_m_);
  const double w = 2.0 * M_PI / length_m_;
  return turn_rad_ * w * std::cos(w * s);
}

double PlannedPath::maxCurvature() const { return std::abs(turn_rad_) * 2.0 * M_PI / length_m_; }

Eigen::Vector2d PlannedPath::integrate(double s0, double s1) const {
  const double half = 0.5 * (s1 - s0), mid = 0.5 * (s0 + s1);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = 0; k < 5; ++k) {
    const double psi = heading(mid + half * kGaussX[k]);
    sum += kGaussW[k] * Eigen::Vector2d(std::cos(psi), std::sin(psi));
  }
  return half * sum;
}

Eigen::Vector2d PlannedPath::position(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length_m_);
  const std::size_t i = std::min(nodes_.size() - 1, static_cast<std::size_t>(s / node_spacing_m_));
  const double s_node = static_cast<double>(i) * node_spacing_m_;
  return nodes_[i] + integrate(s_node, s);
}

std::vector<Eigen::Vector2d> PlannedPath::waypoints(double spacing_m) const {
  if (!std::isfinite(spacing_m) || !(spacing_m > 0.0))
    throw std::invalid_argument("PlannedPath::waypoints: spacing_m must be positive");
  std::vector<Eigen::Vector2d> out;
  const auto n = static_cast<std::size_t>(std::floor(length_m_ / spacing_m + 1e-9));
  for (std::size_t i = 0; i <= n; ++i) out.push_back(position(static_cast<double>(i) * spacing_m));
  if ((static_cast<double>(n) * spacing_m) < length_m_ - 1e-9) out.push_back(position(length_m_));
  return out;
}

}  // namespace tilam::sim

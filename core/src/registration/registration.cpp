#include "tilam/core/registration/registration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "tilam/core/registration/kdtree.h"
#include "tilam/core/registration/local_geometry.h"
#include "tilam/core/registration/voxel_grid.h"

namespace tilam {
namespace detail {

// One resolution level of a prepared cloud: what the solver needs, computed once.
struct CloudLevel {
  std::vector<Eigen::Vector3d> points;
  KdTree tree;                               // built when the role and metric need it
  std::vector<Eigen::Vector3d> normals;      // target, point-to-plane
  std::vector<Eigen::Matrix3d> covariances;  // GICP
};

struct PreparedCloud {
  std::vector<CloudLevel> levels;  // coarse to fine: the last level is the fine one
  bool has_normals = false;
  bool has_covariances = false;
  double voxel_size_m = 0.0;
  double coarse_voxel_size_m = 0.0;
  int num_neighbors = 0;
  double plane_epsilon = 0.0;
};

}  // namespace detail

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Clock = std::chrono::steady_clock;
using detail::CloudLevel;
using detail::PreparedCloud;

constexpr std::uint32_t kNoMatch = std::numeric_limits<std::uint32_t>::max();
// Sources below this many points per task are summed on one thread; the split does not depend on the thread
// count (parallel_deterministic_reduce), so sums are bit-identical on 1 or many threads.
constexpr std::size_t kReduceGrain = 256;
// Shape test of a cloud: an eigenvalue of its covariance below this fraction of the largest is zero.
constexpr double kFlatEigenRatio = 1e-10;
// Levenberg-Marquardt: initial damping, and how many damped steps are tried before the cost is declared at
// its minimum for the current correspondences.
constexpr double kInitialLambda = 1e-4;
constexpr int kMaxDampingTries = 8;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// The SE(3) exponential of delta = (omega, v) (e.g. Barfoot, "State Estimation for Robotics", eq. 7.85).
Eigen::Isometry3d se3Exp(const Vector6d& delta) {
  const Eigen::Vector3d omega = delta.head<3>();
  const double theta = omega.norm();
  const Eigen::Matrix3d W = skew(omega);
  Eigen::Matrix3d R;
  Eigen::Matrix3d V;
  if (theta < 1e-9) {
    R = Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  } else {
    R = Eigen::AngleAxisd(theta, omega / theta).toRotationMatrix();
    const double t2 = theta * theta;
    V = Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * W +
        (theta - std::sin(theta)) / (t2 * theta) * W * W;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = V * delta.tail<3>();
  return T;
}

Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  out.translation() = T.translation();
  return out;
}

enum class Role { Target, Source };

struct Needs {
  bool tree = false;
  bool normals = false;
  bool covariances = false;
};

Needs needsOf(Role role, RegistrationMetric metric) {
  if (role == Role::Target)
    return {true, metric == RegistrationMetric::PointToPlane, metric == RegistrationMetric::Gicp};
  return {metric == RegistrationMetric::Gicp, false, metric == RegistrationMetric::Gicp};
}

std::size_t minPoints(const Needs& needs, int num_neighbors) {
  return needs.normals || needs.covariances ? static_cast<std::size_t>(std::max(num_neighbors, 3)) : 3;
}

// Rejects clouds whose extent is (numerically) a point, a line, or -- when the metric needs a 3D structure -- a
// plane: their registration has unconstrained directions whatever the solver does.
Status checkShape(const std::vector<Eigen::Vector3d>& points, bool need_3d) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov.noalias() += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(ev[2] > 0.0)) return Error("all points coincide");
  if (ev[1] <= kFlatEigenRatio * ev[2]) return Error("the points are collinear");
  if (need_3d && ev[0] <= kFlatEigenRatio * ev[2])
    return Error("the points are coplanar, and the metric needs a 3D structure");
  return Status::ok();
}

Result<std::shared_ptr<const PreparedCloud>> prepareCloud(const PointCloud& cloud, const RegistrationSettings& s,
                                                          Role role) {
  const std::string name = role == Role::Target ? "target" : "source";
  if (Status st = cloud.validate(); !st) return st.error().withContext(name);
  if (cloud.empty()) return Error(name + ": the cloud is empty");
  const Needs needs = needsOf(role, s.metric);

  auto prepared = std::make_shared<PreparedCloud>();
  prepared->has_normals = needs.normals;
  prepared->has_covariances = needs.covariances;
  prepared->voxel_size_m = s.voxel_size_m;
  prepared->coarse_voxel_size_m = s.coarse_voxel_size_m;
  prepared->num_neighbors = s.num_neighbors;
  prepared->plane_epsilon = s.plane_epsilon;

  PointCloud fine;
  fine.points = s.voxel_size_m > 0.0 ? voxelCentroids(cloud.points, s.voxel_size_m) : cloud.points;
  const std::size_t min_points = minPoints(needs, s.num_neighbors);
  if (fine.size() < min_points) {
    std::ostringstream msg;
    msg << name << ": " << fine.size() << " point(s) after voxel reduction (voxel_size_m = " << s.voxel_size_m
        << "), at least " << min_points << " needed";
    return Error(msg.str());
  }
  if (Status st = checkShape(fine.points, s.metric != RegistrationMetric::PointToPoint); !st)
    return st.error().withContext(name);

  std::vector<std::vector<Eigen::Vector3d>> level_points;
  if (s.coarse_voxel_size_m > 0.0) {
    std::vector<Eigen::Vector3d> coarse = voxelCentroids(fine.points, s.coarse_voxel_size_m);
    // A coarse level too small to estimate local geometry is skipped (the fine level still runs).
    if (coarse.size() >= min_points) level_points.push_back(std::move(coarse));
  }
  level_points.push_back(std::move(fine.points));

  prepared->levels.resize(level_points.size());
  for (std::size_t l = 0; l < level_points.size(); ++l) {
    CloudLevel& level = prepared->levels[l];
    level.points = std::move(level_points[l]);
    if (!needs.tree) continue;
    level.tree = KdTree(level.points);
    if (needs.normals || needs.covariances) {
      LocalGeometry g =
          estimateLocalGeometry(level.tree, s.num_neighbors, needs.normals, needs.covariances, s.plane_epsilon);
      level.normals = std::move(g.normals);
      level.covariances = std::move(g.covariances);
    }
  }
  return std::shared_ptr<const PreparedCloud>(std::move(prepared));
}

Status checkInitialGuess(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return Error("initial guess: the transform has a non-finite entry");
  const Eigen::Matrix3d R = T.linear();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || R.determinant() < 0.0 ||
      (T.matrix().row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12) {
    std::ostringstream msg;
    msg << "initial guess: not a rigid transform (|R^T R - I| = " << orthogonality << ", det R = " << R.determinant()
        << ")";
    return Error(msg.str());
  }
  return Status::ok();
}

// Sums over correspondences. H and g are J^T W J and J^T W r of the residual r = q - T Exp(delta) p.
struct Accumulator {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double cost = 0.0;
  std::size_t inliers = 0;
  double sum_sq_distance = 0.0;                          // |q - T p|²
  Eigen::Vector3d sum_source = Eigen::Vector3d::Zero();  // p in the source frame
  double sum_sq_radius = 0.0;                            // |p|²

  void add(const Accumulator& o) {
    H += o.H;
    g += o.g;
    cost += o.cost;
    inliers += o.inliers;
    sum_sq_distance += o.sum_sq_distance;
    sum_source += o.sum_source;
    sum_sq_radius += o.sum_sq_radius;
  }
};

// One level of the optimisation: source level against target level with fixed settings.
class LevelSolver {
 public:
  LevelSolver(const CloudLevel& target, const CloudLevel& source, double max_correspondence_m, double kernel_scale_m,
              const RegistrationSettings& s)
      : target_(target),
        source_(source),
        s_(s),
        max_correspondence_m_(max_correspondence_m),
        kernel_scale_m_(kernel_scale_m),
        match_(source.points.size(), kNoMatch),
        weight_(source.points.size(), 0.0),
        cache_(s.search == NeighborSearch::CachedKdTree ? source.points.size() : 0, KdTree::kNoLeaf) {}

  // Finds the correspondences at T and linearises there (kiss-icp and small_gicp do the same per iteration).
  Accumulator linearize(const Eigen::Isometry3d& T) {
    return reduce([&](std::size_t i, Accumulator& acc) {
      const Eigen::Vector3d p = T * source_.points[i];
      const std::optional<Neighbor> nn = cache_.empty()
                                             ? target_.tree.nearest(p, max_correspondence_m_)
                                             : target_.tree.nearestCached(p, cache_[i], max_correspondence_m_);
      if (!nn) {
        match_[i] = kNoMatch;
        return;
      }
      match_[i] = nn->index;
      term<true>(i, T, acc);
    });
  }

  // The cost at T with the correspondences and weights of the last linearisation.
  double cost(const Eigen::Isometry3d& T) {
    return reduce([&](std::size_t i, Accumulator& acc) {
             if (match_[i] != kNoMatch) term<false>(i, T, acc);
           })
        .cost;
  }

 private:
  template <class F>
  Accumulator reduce(const F& per_point) {
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, source_.points.size(), kReduceGrain), Accumulator{},
        [&](const tbb::blocked_range<std::size_t>& r, Accumulator acc) {
          for (std::size_t i = r.begin(); i < r.end(); ++i) per_point(i, acc);
          return acc;
        },
        [](Accumulator a, const Accumulator& b) {
          a.add(b);
          return a;
        });
  }

  double robustWeight(double residual_m) const {
    const double c = kernel_scale_m_;
    switch (s_.kernel) {
      case RobustKernel::None:
        return 1.0;
      case RobustKernel::Huber:
        return residual_m <= c ? 1.0 : c / residual_m;
      case RobustKernel::Cauchy:
        return 1.0 / (1.0 + (residual_m / c) * (residual_m / c));
    }
    return 1.0;
  }

  // Adds the term of source point i, matched to target point match_[i], at T. With kLinearize the robust
  // weight is recomputed (IRLS) and H, g and the statistics are accumulated; without, only the cost with the
  // stored weight (Levenberg-Marquardt's trial steps).
  template <bool kLinearize>
  void term(std::size_t i, const Eigen::Isometry3d& T, Accumulator& acc) {
    const std::uint32_t j = match_[i];
    const Eigen::Vector3d& ps = source_.points[i];
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d r = target_.points[j] - T * ps;
    double w = weight_[i];
    switch (s_.metric) {
      case RegistrationMetric::PointToPoint: {
        if constexpr (kLinearize) w = weight_[i] = robustWeight(r.norm());
        acc.cost += w * r.squaredNorm();
        if constexpr (kLinearize) {
          // J = [R [p]x, -R]; J^T J = [[p]x^T [p]x, -[p]x^T; -[p]x, I] since R^T R = I.
          const Eigen::Matrix3d P = skew(ps);
          const Eigen::Vector3d rs = R.transpose() * r;
          acc.H.topLeftCorner<3, 3>().noalias() += w * P.transpose() * P;
          acc.H.topRightCorner<3, 3>().noalias() -= w * P.transpose();
          acc.H.bottomLeftCorner<3, 3>().noalias() -= w * P;
          acc.H.bottomRightCorner<3, 3>().diagonal().array() += w;
          acc.g.head<3>().noalias() += w * P.transpose() * rs;
          acc.g.tail<3>().noalias() -= w * rs;
        }
        break;
      }
      case RegistrationMetric::PointToPlane: {
        const Eigen::Vector3d& n = target_.normals[j];
        const double e = n.dot(r);
        if constexpr (kLinearize) w = weight_[i] = robustWeight(std::abs(e));
        acc.cost += w * e * e;
        if constexpr (kLinearize) {
          // n^T J = [(R^T n x p)^T, -(R^T n)^T].
          const Eigen::Vector3d a = R.transpose() * n;
          Vector6d J;
          J << a.cross(ps), -a;
          acc.H.noalias() += w * J * J.transpose();
          acc.g.noalias() += (w * e) * J;
        }
        break;
      }
      case RegistrationMetric::Gicp: {
        // Segal et al. 2009, eq. 2: the information of the difference is (C_q + R C_p R^T)^-1.
        const Eigen::Matrix3d C = target_.covariances[j] + R * source_.covariances[i] * R.transpose();
        const Eigen::Matrix3d M = C.inverse();
        const Eigen::Vector3d Mr = M * r;
        if constexpr (kLinearize) w = weight_[i] = robustWeight(r.norm());
        acc.cost += w * r.dot(Mr);
        if constexpr (kLinearize) {
          Eigen::Matrix<double, 3, 6> J;
          J.leftCols<3>() = R * skew(ps);
          J.rightCols<3>() = -R;
          const Eigen::Matrix<double, 3, 6> MJ = M * J;
          acc.H.noalias() += w * J.transpose() * MJ;
          acc.g.noalias() += w * J.transpose() * Mr;
        }
        break;
      }
    }
    if constexpr (kLinearize) {
      ++acc.inliers;
      acc.sum_sq_distance += r.squaredNorm();
      acc.sum_source += ps;
      acc.sum_sq_radius += ps.squaredNorm();
    }
  }

  const CloudLevel& target_;
  const CloudLevel& source_;
  const RegistrationSettings& s_;
  double max_correspondence_m_;
  double kernel_scale_m_;
  std::vector<std::uint32_t> match_;
  std::vector<double> weight_;
  std::vector<KdTree::LeafId> cache_;
};

// How well the data constrains the weakest direction: the smallest over the largest eigenvalue of H, with the
// perturbation moved to the centroid c of the matched source points (delta = Ad delta', Ad = [I 0; [c]x I]) and
// its rotation block scaled by their RMS distance from c, so that the number depends neither on where the
// source frame's origin is nor on the units.
double informationRatio(const Matrix6d& H, const Accumulator& acc) {
  if (acc.inliers == 0) return 0.0;
  const double n = static_cast<double>(acc.inliers);
  const Eigen::Vector3d c = acc.sum_source / n;
  const double spread_sq = std::max(acc.sum_sq_radius / n - c.squaredNorm(), 0.0);
  Matrix6d Ad = Matrix6d::Identity();
  Ad.bottomLeftCorner<3, 3>() = skew(c);
  Vector6d scale = Vector6d::Ones();
  if (spread_sq > 0.0) scale.head<3>().setConstant(1.0 / std::sqrt(spread_sq));
  const Matrix6d Hs = scale.asDiagonal() * (Ad.transpose() * H * Ad) * scale.asDiagonal();
  const Vector6d ev = Eigen::SelfAdjointEigenSolver<Matrix6d>(Hs, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(ev[5] > 0.0)) return 0.0;
  return std::max(0.0, ev[0] / ev[5]);
}

struct LevelOutcome {
  Accumulator final;  // linearisation at the returned transform
  bool converged = false;
  bool numerical_failure = false;
  int iterations = 0;
};

Result<RegistrationResult> solve(const PreparedCloud& target, const PreparedCloud& source,
                                 const Eigen::Isometry3d& T_init, const RegistrationSettings& s,
                                 const ProgressCallback& progress, double preprocess_s) {
  const auto t0 = Clock::now();
  RegistrationResult result;
  result.preprocess_s = preprocess_s;
  result.num_target_points = target.levels.back().points.size();
  result.num_source_points = source.levels.back().points.size();
  const bool coarse = target.levels.size() == 2 && source.levels.size() == 2;
  const std::size_t num_levels = coarse ? 2 : 1;

  Eigen::Isometry3d T = orthonormalized(T_init);
  LevelOutcome outcome;
  for (std::size_t l = 0; l < num_levels; ++l) {
    const CloudLevel& tl = target.levels[target.levels.size() - num_levels + l];
    const CloudLevel& sl = source.levels[source.levels.size() - num_levels + l];
    const bool fine = l + 1 == num_levels;
    LevelSolver solver(tl, sl, fine ? s.max_correspondence_m : s.coarse_max_correspondence_m,
                       fine ? s.kernel_scale_m : s.coarse_kernel_scale_m, s);
    outcome = LevelOutcome{};
    double lambda = kInitialLambda;
    bool last_step_small = false;
    for (int iteration = 0;; ++iteration) {
      const double fraction = (static_cast<double>(l) + static_cast<double>(iteration) / s.max_iterations) /
                              static_cast<double>(num_levels);
      if (!reportProgress(progress, std::min(fraction, 1.0), "registration")) return Error("registration: cancelled");
      outcome.final = solver.linearize(T);
      if (outcome.final.inliers < kMinRegistrationInliers) break;
      if (last_step_small) {
        outcome.converged = true;
        break;
      }
      if (iteration == s.max_iterations) break;

      const Accumulator& acc = outcome.final;
      Vector6d delta = Vector6d::Zero();
      if (s.optimizer == Optimizer::GaussNewton) {
        delta = -acc.H.ldlt().solve(acc.g);
        if (!delta.allFinite()) {
          outcome.numerical_failure = true;
          break;
        }
        T = orthonormalized(T * se3Exp(delta));
      } else {
        // Levenberg-Marquardt with Marquardt's scaling (H + lambda diag H), correspondences fixed.
        bool improved = false;
        for (int attempt = 0; attempt < kMaxDampingTries; ++attempt) {
          Matrix6d Hd = acc.H;
          Hd.diagonal() += lambda * acc.H.diagonal().cwiseMax(1e-12);
          delta = -Hd.ldlt().solve(acc.g);
          if (!delta.allFinite()) {
            lambda *= 10.0;
            continue;
          }
          const Eigen::Isometry3d T_new = orthonormalized(T * se3Exp(delta));
          if (solver.cost(T_new) <= acc.cost) {
            T = T_new;
            lambda = std::max(lambda / 10.0, 1e-12);
            improved = true;
            break;
          }
          lambda *= 10.0;
        }
        if (!improved) {
          // No damped step lowers the cost for these correspondences: a fixed point of ICP.
          outcome.converged = true;
          break;
        }
      }
      ++outcome.iterations;
      last_step_small =
          delta.head<3>().norm() < s.rotation_tolerance_rad && delta.tail<3>().norm() < s.translation_tolerance_m;
    }
    result.iterations += outcome.iterations;
    if (outcome.final.inliers < kMinRegistrationInliers || outcome.numerical_failure) break;
  }

  const Accumulator& acc = outcome.final;
  result.T_target_source = T;
  result.converged = outcome.converged;
  result.num_inliers = acc.inliers;
  result.inlier_ratio = result.num_source_points > 0
                            ? static_cast<double>(acc.inliers) / static_cast<double>(result.num_source_points)
                            : 0.0;
  if (acc.inliers > 0) {
    result.rms_m = std::sqrt(acc.sum_sq_distance / static_cast<double>(acc.inliers));
    result.final_cost = acc.cost;
    result.information = 0.5 * (acc.H + acc.H.transpose());
    result.information_ratio = informationRatio(result.information, acc);
  }

  // The quality gate: every failed check is named.
  std::vector<std::string> reasons;
  std::ostringstream msg;
  if (outcome.numerical_failure) reasons.emplace_back("the normal equations could not be solved");
  if (acc.inliers < kMinRegistrationInliers) {
    msg.str("");
    msg << "only " << acc.inliers << " correspondence(s) within max_correspondence_m";
    reasons.push_back(msg.str());
  } else {
    if (!result.converged) {
      msg.str("");
      msg << "not converged after " << result.iterations << " iterations";
      reasons.push_back(msg.str());
    }
    if (result.inlier_ratio < s.min_inlier_ratio) {
      msg.str("");
      msg << "inlier ratio " << result.inlier_ratio << " < min_inlier_ratio " << s.min_inlier_ratio
          << " (too little overlap?)";
      reasons.push_back(msg.str());
    }
    if (result.rms_m > s.max_rms_m) {
      msg.str("");
      msg << "rms " << result.rms_m << " m > max_rms_m " << s.max_rms_m;
      reasons.push_back(msg.str());
    }
    if (result.information_ratio < s.min_information_ratio) {
      msg.str("");
      msg << "degenerate geometry: information ratio " << result.information_ratio << " < min_information_ratio "
          << s.min_information_ratio;
      reasons.push_back(msg.str());
    }
  }
  result.accepted = reasons.empty();
  for (const auto& r : reasons) result.rejection_reason += (result.rejection_reason.empty() ? "" : "; ") + r;
  result.optimize_s = secondsSince(t0);
  if (!reportProgress(progress, 1.0, "registration")) return Error("registration: cancelled");
  return result;
}

template <class F>
auto runInArena(int num_threads, F&& f) {
  tbb::task_arena arena(num_threads > 0 ? num_threads : tbb::task_arena::automatic);
  return arena.execute(std::forward<F>(f));
}

Status checkPreparedMatches(const PreparedCloud& t, const RegistrationSettings& s) {
  const auto mismatch = [](const char* field, double prepared, double now) {
    std::ostringstream msg;
    msg << "prepared target: " << field << " was " << prepared << " at preparation, is " << now << " now";
    return Error(msg.str());
  };
  if (t.voxel_size_m != s.voxel_size_m) return mismatch("voxel_size_m", t.voxel_size_m, s.voxel_size_m);
  if (t.coarse_voxel_size_m != s.coarse_voxel_size_m)
    return mismatch("coarse_voxel_size_m", t.coarse_voxel_size_m, s.coarse_voxel_size_m);
  const Needs needs = needsOf(Role::Target, s.metric);
  if ((needs.normals && !t.has_normals) || (needs.covariances && !t.has_covariances))
    return Error(std::string("prepared target: prepared for another metric than '") + toString(s.metric) + "'");
  if (needs.normals || needs.covariances) {
    if (t.num_neighbors != s.num_neighbors) return mismatch("num_neighbors", t.num_neighbors, s.num_neighbors);
    if (needs.covariances && t.plane_epsilon != s.plane_epsilon)
      return mismatch("plane_epsilon", t.plane_epsilon, s.plane_epsilon);
  }
  return Status::ok();
}

}  // namespace

Result<RegistrationTarget> RegistrationTarget::prepare(const PointCloud& target, const RegistrationSettings& settings) {
  if (Status st = settings.validate(); !st) return st.error();
  return runInArena(settings.num_threads, [&]() -> Result<RegistrationTarget> {
    auto prepared = prepareCloud(target, settings, Role::Target);
    if (!prepared) return prepared.error();
    return RegistrationTarget(std::move(prepared).value());
  });
}

std::size_t RegistrationTarget::numPoints() const { return impl_ ? impl_->levels.back().points.size() : 0; }

Result<RegistrationResult> registerClouds(const PointCloud& target, const PointCloud& source,
                                          const Eigen::Isometry3d& T_target_source_init,
                                          const RegistrationSettings& settings, const ProgressCallback& progress) {
  if (Status st = settings.validate(); !st) return st.error();
  if (Status st = checkInitialGuess(T_target_source_init); !st) return st.error();
  return runInArena(settings.num_threads, [&]() -> Result<RegistrationResult> {
    const auto t0 = Clock::now();
    if (!reportProgress(progress, 0.0, "registration: preprocessing")) return Error("registration: cancelled");
    std::optional<Result<std::shared_ptr<const PreparedCloud>>> t;
    std::optional<Result<std::shared_ptr<const PreparedCloud>>> src;
    tbb::parallel_invoke([&] { t.emplace(prepareCloud(target, settings, Role::Target)); },
                         [&] { src.emplace(prepareCloud(source, settings, Role::Source)); });
    if (!*t) return t->error();
    if (!*src) return src->error();
    return solve(*t->value(), *src->value(), T_target_source_init, settings, progress, secondsSince(t0));
  });
}

Result<RegistrationResult> registerClouds(const RegistrationTarget& target, const PointCloud& source,
                                          const Eigen::Isometry3d& T_target_source_init,
                                          const RegistrationSettings& settings, const ProgressCallback& progress) {
  if (!target.impl_) throw std::invalid_argument("registerClouds: the RegistrationTarget was not prepared");
  if (Status st = settings.validate(); !st) return st.error();
  if (Status st = checkPreparedMatches(*target.impl_, settings); !st) return st.error();
  if (Status st = checkInitialGuess(T_target_source_init); !st) return st.error();
  return runInArena(settings.num_threads, [&]() -> Result<RegistrationResult> {
    const auto t0 = Clock::now();
    if (!reportProgress(progress, 0.0, "registration: preprocessing")) return Error("registration: cancelled");
    auto src = prepareCloud(source, settings, Role::Source);
    if (!src) return src.error();
    return solve(*target.impl_, *src.value(), T_target_source_init, settings, progress, secondsSince(t0));
  });
}

}  // namespace tilam

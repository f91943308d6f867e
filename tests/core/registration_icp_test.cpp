// The ICP engine: analytic fixtures with known motion for every metric and search, the quality gate, degenerate
// inputs, determinism across thread counts, and the information matrix against finite differences.
#include "tilam/core/registration/registration.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "registration_test_util.h"
#include "tilam/core/registration/kdtree.h"
#include "tilam/core/registration/local_geometry.h"

namespace tilam {
namespace {

using test::makeRigid;
using test::rotationError;
using test::translationError;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kDeg = M_PI / 180.0;

const Eigen::Isometry3d& trueMotion() {
  static const Eigen::Isometry3d T = makeRigid({0.4, -0.3, 0.2}, {0.2, 0.3, 1.0}, 6.0 * kDeg);
  return T;
}
const Eigen::Isometry3d& perturbation() {
  static const Eigen::Isometry3d T = makeRigid({0.15, 0.1, -0.1}, {1.0, -0.5, 0.2}, 2.0 * kDeg);
  return T;
}

// Exact fixture: the source is the target moved by T^-1, point for point, so the cost is zero at T exactly.
RegistrationSettings exactSettings(RegistrationMetric metric, NeighborSearch search) {
  RegistrationSettings s;
  s.metric = metric;
  s.search = search;
  s.voxel_size_m = 0.0;
  s.coarse_voxel_size_m = 0.0;
  s.max_iterations = 100;
  s.translation_tolerance_m = 1e-8;
  s.rotation_tolerance_rad = 1e-8;
  return s;
}

std::string describe(const RegistrationSettings& s) {
  return std::string(toString(s.metric)) + "/" + toString(s.search) + "/" + toString(s.optimizer);
}

TEST(Registration, ExactFixtureRecoversTAndItsInverseForEveryMetricAndSearch) {
  const PointCloud target = test::structuredScene(6000, 1);
  const PointCloud source = transformed(target, trueMotion().inverse());
  for (RegistrationMetric metric :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    for (NeighborSearch search : {NeighborSearch::KdTree, NeighborSearch::CachedKdTree}) {
      for (Optimizer optimizer : {Optimizer::GaussNewton, Optimizer::LevenbergMarquardt}) {
        RegistrationSettings s = exactSettings(metric, search);
        s.optimizer = optimizer;
        const auto forward = registerClouds(target, source, trueMotion() * perturbation(), s);
        ASSERT_TRUE(forward) << forward.message();
        EXPECT_TRUE(forward->converged) << describe(s);
        EXPECT_TRUE(forward->accepted) << describe(s) << ": " << forward->rejection_reason;
        EXPECT_LT(translationError(forward->T_target_source, trueMotion()), 1e-6) << describe(s);
        EXPECT_LT(rotationError(forward->T_target_source, trueMotion()), 1e-6) << describe(s);
        EXPECT_NEAR(forward->rms_m, 0.0, 1e-6);
        EXPECT_EQ(forward->num_inliers, target.size());

        const auto backward = registerClouds(source, target, trueMotion().inverse() * perturbation(), s);
        ASSERT_TRUE(backward) << backward.message();
        EXPECT_LT(translationError(backward->T_target_source, trueMotion().inverse()), 1e-6) << describe(s);
        EXPECT_LT(rotationError(backward->T_target_source, trueMotion().inverse()), 1e-6) << describe(s);
      }
    }
  }
}

TEST(Registration, CachedAndPlainSearchFollowTheSamePath) {
  const PointCloud target = test::structuredScene(20000, 2, 0.01);
  const PointCloud source = transformed(test::structuredScene(20000, 3, 0.01), trueMotion().inverse());
  RegistrationSettings plain;
  plain.search = NeighborSearch::KdTree;
  RegistrationSettings cached = plain;
  cached.search = NeighborSearch::CachedKdTree;
  const auto a = registerClouds(target, source, Eigen::Isometry3d::Identity(), plain);
  const auto b = registerClouds(target, source, Eigen::Isometry3d::Identity(), cached);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->iterations, b->iterations);
  EXPECT_EQ(a->num_inliers, b->num_inliers);
  EXPECT_TRUE(a->T_target_source.isApprox(b->T_target_source, 1e-12));
}

// Independent samples of the same surfaces with 1 cm noise, default settings (voxel reduction, coarse level,
// robust kernel) from the identity: every metric lands within a few millimetres of T.
TEST(Registration, DefaultSettingsRecoverKnownMotionOnNoisyIndependentSamples) {
  const PointCloud target = test::structuredScene(40000, 4, 0.01);
  const PointCloud source = transformed(test::structuredScene(40000, 5, 0.01), trueMotion().inverse());
  for (RegistrationMetric metric :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    RegistrationSettings s;
    s.metric = metric;
    // The paper's point-to-point ICP converges linearly while it slides along surfaces: it needs more steps.
    if (metric == RegistrationMetric::PointToPoint) s.max_iterations = 200;
    const auto r = registerClouds(target, source, Eigen::Isometry3d::Identity(), s);
    ASSERT_TRUE(r) << r.message();
    EXPECT_TRUE(r->accepted) << toString(metric) << ": " << r->rejection_reason;
    EXPECT_LT(translationError(r->T_target_source, trueMotion()), 0.01) << toString(metric);
    EXPECT_LT(rotationError(r->T_target_source, trueMotion()), 0.1 * kDeg) << toString(metric);
    EXPECT_GT(r->inlier_ratio, 0.9);
    EXPECT_GT(r->preprocess_s, 0.0);
    EXPECT_GT(r->optimize_s, 0.0);
  }
}

TEST(Registration, LargeInitialErrorConvergesThroughTheCoarseLevel) {
  const PointCloud target = test::structuredScene(40000, 6, 0.01);
  const Eigen::Isometry3d T = makeRigid({1.0, -0.8, 0.1}, {0.1, -0.1, 1.0}, 15.0 * kDeg);
  const PointCloud source = transformed(test::structuredScene(40000, 7, 0.01), T.inverse());
  const auto r = registerClouds(target, source, Eigen::Isometry3d::Identity(), RegistrationSettings{});
  ASSERT_TRUE(r) << r.message();
  EXPECT_TRUE(r->accepted) << r->rejection_reason;
  EXPECT_LT(translationError(r->T_target_source, T), 0.01);
  EXPECT_LT(rotationError(r->T_target_source, T), 0.1 * kDeg);
}

TEST(Registration, PreparedTargetGivesTheOneShotResult) {
  const PointCloud target = test::structuredScene(20000, 8, 0.01);
  const PointCloud source = transformed(test::structuredScene(20000, 9, 0.01), trueMotion().inverse());
  const RegistrationSettings s;
  const auto prepared = RegistrationTarget::prepare(target, s);
  ASSERT_TRUE(prepared) << prepared.message();
  EXPECT_GT(prepared->numPoints(), 1000u);
  const auto a = registerClouds(*prepared, source, Eigen::Isometry3d::Identity(), s);
  const auto b = registerClouds(target, source, Eigen::Isometry3d::Identity(), s);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(a->T_target_source.isApprox(b->T_target_source, 1e-12));
  EXPECT_EQ(a->num_target_points, prepared->numPoints());

  RegistrationSettings other = s;
  other.voxel_size_m = 0.3;
  const auto mismatch = registerClouds(*prepared, source, Eigen::Isometry3d::Identity(), other);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.message().find("voxel_size_m"), std::string::npos) << mismatch.message();
  other = s;
  other.metric = RegistrationMetric::PointToPlane;  // needs normals, which a GICP target does not have
  EXPECT_FALSE(registerClouds(*prepared, source, Eigen::Isometry3d::Identity(), other));
}

TEST(Registration, SmallOverlapIsRejectedByTheInlierRatio) {
  const PointCloud scene = test::structuredScene(40000, 10, 0.01);
  PointCloud target;
  PointCloud source;
  for (const auto& p : scene.points) {
    if (p.x() < 0.0) target.points.push_back(p);
    if (p.x() > -1.5) source.points.push_back(p);
  }
  const auto r = registerClouds(target, source, Eigen::Isometry3d::Identity(), RegistrationSettings{});
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->accepted);
  EXPECT_LT(r->inlier_ratio, RegistrationSettings{}.min_inlier_ratio);
  EXPECT_NE(r->rejection_reason.find("inlier ratio"), std::string::npos) << r->rejection_reason;
}

TEST(Registration, RunOutOfIterationsIsRejectedAsNotConverged) {
  const PointCloud target = test::structuredScene(20000, 11, 0.01);
  const PointCloud source = transformed(test::structuredScene(20000, 12, 0.01), trueMotion().inverse());
  RegistrationSettings s;
  s.max_iterations = 1;
  const auto r = registerClouds(target, source, Eigen::Isometry3d::Identity(), s);
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->converged);
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->rejection_reason.find("not converged"), std::string::npos) << r->rejection_reason;
}

// Seven corners of a cube matched to themselves: an exact fit at the identity, every point an inlier. With one
// corner fewer than kMinRegistrationInliers the gate refuses the fit, which leaves the covariance scale
// final_cost / (num_inliers - 6) no residual degree of freedom; with kMinRegistrationInliers it accepts.
TEST(Registration, FewerInliersThanTheMinimumAreRejected) {
  ASSERT_EQ(kMinRegistrationInliers, 7u) << "the fixture below has seven points";
  PointCloud target;
  for (int k = 0; k < 7; ++k) target.points.emplace_back(k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0);
  RegistrationSettings s;
  s.metric = RegistrationMetric::PointToPoint;
  s.voxel_size_m = 0.0;
  s.coarse_voxel_size_m = 0.0;
  for (std::size_t n : {kMinRegistrationInliers - 1, kMinRegistrationInliers}) {
    PointCloud source;
    source.points.assign(target.points.begin(), target.points.begin() + static_cast<std::ptrdiff_t>(n));
    const auto r = registerClouds(target, source, Eigen::Isometry3d::Identity(), s);
    ASSERT_TRUE(r) << r.message();
    EXPECT_EQ(r->num_inliers, n);
    EXPECT_EQ(r->accepted, n >= kMinRegistrationInliers) << n << " inliers: " << r->rejection_reason;
    if (n < kMinRegistrationInliers) {
      EXPECT_NE(r->rejection_reason.find("only 6 correspondence(s)"), std::string::npos) << r->rejection_reason;
    }
  }
}

// A corridor (floor and two parallel walls, long in x): nothing fixes the translation along x.
TEST(Registration, CorridorIsRejectedAsDegenerate) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud corridor;
  for (int i = 0; i < 20000; ++i) {
    const double x = -20.0 + 40.0 * u(rng);
    const double w = u(rng);
    if (w < 0.4)
      corridor.points.emplace_back(x, -2.0 + 4.0 * u(rng), 0.0);
    else if (w < 0.7)
      corridor.points.emplace_back(x, -2.0, 3.0 * u(rng));
    else
      corridor.points.emplace_back(x, 2.0, 3.0 * u(rng));
  }
  // Point-to-point's Hessian has full rank whatever the scene: the gate cannot see this for it.
  for (RegistrationMetric metric : {RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    RegistrationSettings s;
    s.metric = metric;
    const auto r = registerClouds(corridor, corridor, Eigen::Isometry3d::Identity(), s);
    ASSERT_TRUE(r) << r.message();
    EXPECT_FALSE(r->accepted) << toString(metric) << " information ratio " << r->information_ratio;
    EXPECT_NE(r->rejection_reason.find("degenerate"), std::string::npos)
        << toString(metric) << ": " << r->rejection_reason;
  }
}

TEST(Registration, DegenerateInputsAreErrorsNotCrashes) {
  const PointCloud good = test::structuredScene(5000, 14);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const RegistrationSettings s;
  const auto expectError = [&](const PointCloud& target, const PointCloud& source, const Eigen::Isometry3d& T,
                               const RegistrationSettings& settings, const std::string& needle) {
    const auto r = registerClouds(target, source, T, settings);
    ASSERT_FALSE(r) << "expected an error mentioning '" << needle << "'";
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  expectError(PointCloud{}, good, I, s, "target: the cloud is empty");
  expectError(good, PointCloud{}, I, s, "source: the cloud is empty");
  PointCloud one;
  one.points = {{1.0, 2.0, 3.0}};
  expectError(good, one, I, s, "source: 1 point(s)");
  RegistrationSettings p2p = s;
  p2p.metric = RegistrationMetric::PointToPoint;
  expectError(one, good, I, p2p, "target: 1 point(s)");

  PointCloud line;
  PointCloud plane;
  for (int i = 0; i < 2000; ++i) {
    line.points.emplace_back(0.01 * i, 0.02 * i, -0.005 * i);
    plane.points.emplace_back(0.1 * (i % 50), 0.1 * (i / 50), 0.0);
  }
  for (RegistrationMetric metric :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    RegistrationSettings m = s;
    m.metric = metric;
    expectError(good, line, I, m, "collinear");
    expectError(line, good, I, m, "collinear");
  }
  RegistrationSettings p2plane = s;
  p2plane.metric = RegistrationMetric::PointToPlane;
  expectError(good, plane, I, s, "coplanar");
  expectError(plane, good, I, p2plane, "coplanar");
  EXPECT_TRUE(registerClouds(plane, plane, I, p2p)) << "point-to-point can register planes";

  PointCloud nan_cloud = good;
  nan_cloud.points[17].y() = std::numeric_limits<double>::quiet_NaN();
  expectError(good, nan_cloud, I, s, "point 17");
  PointCloud inf_cloud = good;
  inf_cloud.points[3].z() = std::numeric_limits<double>::infinity();
  expectError(inf_cloud, good, I, s, "target: point cloud: point 3");

  Eigen::Isometry3d scaled = I;
  scaled.linear() *= 2.0;
  expectError(good, good, scaled, s, "not a rigid transform");
  Eigen::Isometry3d sheared = I;
  sheared.linear()(0, 1) = 0.3;
  expectError(good, good, sheared, s, "not a rigid transform");
  Eigen::Isometry3d mirrored = I;
  mirrored.linear()(2, 2) = -1.0;
  expectError(good, good, mirrored, s, "not a rigid transform");
  Eigen::Isometry3d not_finite = I;
  not_finite.translation().x() = std::numeric_limits<double>::quiet_NaN();
  expectError(good, good, not_finite, s, "non-finite");
}

TEST(RegistrationSettings, ValidateNamesTheBadField) {
  EXPECT_TRUE(RegistrationSettings{}.validate());
  const auto expectBad = [](RegistrationSettings s, const std::string& field) {
    const Status st = s.validate();
    ASSERT_FALSE(st) << field;
    EXPECT_NE(st.message().find(field), std::string::npos) << st.message();
    // The engine refuses them too.
    const PointCloud scene = test::structuredScene(2000, 15);
    const auto r = registerClouds(scene, scene, Eigen::Isometry3d::Identity(), s);
    ASSERT_FALSE(r);
    EXPECT_NE(r.message().find(field), std::string::npos) << r.message();
  };
  RegistrationSettings s;
  s.voxel_size_m = -0.1;
  expectBad(s, "voxel_size_m");
  s = {};
  s.coarse_voxel_size_m = s.voxel_size_m;
  expectBad(s, "coarse_voxel_size_m");
  s = {};
  s.max_correspondence_m = 0.0;
  expectBad(s, "max_correspondence_m");
  s = {};
  s.num_neighbors = 2;
  expectBad(s, "num_neighbors");
  s = {};
  s.kernel = RobustKernel::Huber;
  s.kernel_scale_m = 0.0;
  expectBad(s, "kernel_scale_m");
  s = {};
  s.max_iterations = 0;
  expectBad(s, "max_iterations");
  s = {};
  s.translation_tolerance_m = std::numeric_limits<double>::quiet_NaN();
  expectBad(s, "translation_tolerance_m");
  s = {};
  s.rotation_tolerance_rad = -1.0;
  expectBad(s, "rotation_tolerance_rad");
  s = {};
  s.num_threads = -1;
  expectBad(s, "num_threads");
  s = {};
  s.min_inlier_ratio = 1.5;
  expectBad(s, "min_inlier_ratio");
  s = {};
  s.plane_epsilon = 0.0;
  expectBad(s, "plane_epsilon");
}

TEST(Registration, ResultIsIdenticalOnOneThreadAndOnAllCores) {
  const PointCloud target = test::structuredScene(30000, 16, 0.01);
  const PointCloud source = transformed(test::structuredScene(30000, 17, 0.01), trueMotion().inverse());
  for (RegistrationMetric metric :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    RegistrationSettings one;
    one.metric = metric;
    one.num_threads = 1;
    RegistrationSettings all = one;
    all.num_threads = 0;
    const auto a = registerClouds(target, source, Eigen::Isometry3d::Identity(), one);
    const auto b = registerClouds(target, source, Eigen::Isometry3d::Identity(), all);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->iterations, b->iterations) << toString(metric);
    EXPECT_EQ(a->num_inliers, b->num_inliers) << toString(metric);
    EXPECT_LE((a->T_target_source.matrix() - b->T_target_source.matrix()).norm(), 1e-12) << toString(metric);
    EXPECT_LE((a->information - b->information).norm(), 1e-9 * a->information.norm()) << toString(metric);
  }
}

// The retraction used for finite differences: R Exp(omega), t + R v. It agrees with T Exp(delta) to first order,
// which is all the Hessian at a zero-residual solution depends on.
Eigen::Isometry3d retract(const Eigen::Isometry3d& T, const Vector6d& d) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  if (d.head<3>().norm() > 0.0)
    D.linear() = Eigen::AngleAxisd(d.head<3>().norm(), d.head<3>().normalized()).toRotationMatrix();
  D.translation() = d.tail<3>();
  return T * D;
}

template <class Cost>
Matrix6d finiteDifferenceHessian(const Cost& cost, double h) {
  Matrix6d H;
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      Vector6d ea = Vector6d::Zero();
      Vector6d eb = Vector6d::Zero();
      ea[a] = h;
      eb[b] = h;
      H(a, b) = (cost(ea + eb) - cost(ea - eb) - cost(eb - ea) + cost(-ea - eb)) / (4.0 * h * h);
    }
  }
  return H;
}

void expectSymmetricPsd(const Matrix6d& H) {
  EXPECT_LE((H - H.transpose()).norm(), 1e-12 * H.norm());
  const Vector6d ev = Eigen::SelfAdjointEigenSolver<Matrix6d>(H).eigenvalues();
  EXPECT_GE(ev[0], -1e-9 * ev[5]);
  EXPECT_GT(ev[5], 0.0);
}

TEST(Registration, InformationIsTheHessianOfHalfTheCostRotationFirst) {
  const PointCloud target = test::structuredScene(4000, 18);
  const PointCloud source = transformed(target, trueMotion().inverse());
  const int k = RegistrationSettings{}.num_neighbors;
  const LocalGeometry target_geometry = estimateLocalGeometry(KdTree(target.points), k, true, true);
  const LocalGeometry source_geometry = estimateLocalGeometry(KdTree(source.points), k, false, true);
  for (RegistrationMetric metric :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    const RegistrationSettings s = exactSettings(metric, NeighborSearch::CachedKdTree);
    const auto r = registerClouds(target, source, trueMotion() * perturbation(), s);
    ASSERT_TRUE(r) << r.message();
    const Eigen::Isometry3d T = r->T_target_source;
    // At the solution point i matches point i; half the cost of the metric, as a function of the tangent step.
    const auto cost = [&](const Vector6d& d) {
      const Eigen::Isometry3d Td = retract(T, d);
      double sum = 0.0;
      for (std::size_t i = 0; i < source.size(); ++i) {
        const Eigen::Vector3d res = target.points[i] - Td * source.points[i];
        switch (metric) {
          case RegistrationMetric::PointToPoint:
            sum += res.squaredNorm();
            break;
          case RegistrationMetric::PointToPlane:
            sum += std::pow(target_geometry.normals[i].dot(res), 2);
            break;
          case RegistrationMetric::Gicp: {
            const Eigen::Matrix3d C =
                target_geometry.covariances[i] + Td.linear() * source_geometry.covariances[i] * Td.linear().transpose();
            sum += res.dot(C.inverse() * res);
            break;
          }
        }
      }
      return 0.5 * sum;
    };
    const Matrix6d H_fd = finiteDifferenceHessian(cost, 1e-4);
    expectSymmetricPsd(r->information);
    EXPECT_LE((r->information - H_fd).norm(), 1e-5 * H_fd.norm()) << toString(metric) << "\nengine:\n"
                                                                  << r->information << "\nfinite differences:\n"
                                                                  << H_fd;
  }
}

TEST(Registration, CancellationThroughProgressIsAnError) {
  const PointCloud scene = test::structuredScene(5000, 19);
  int calls = 0;
  const auto r = registerClouds(scene, scene, Eigen::Isometry3d::Identity(), RegistrationSettings{},
                                [&](double fraction, std::string_view) {
                                  EXPECT_GE(fraction, 0.0);
                                  EXPECT_LE(fraction, 1.0);
                                  return ++calls < 3;
                                });
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("cancelled"), std::string::npos);
  EXPECT_EQ(calls, 3);
}

TEST(RegistrationEnums, NamesRoundTripAndUnknownNamesListTheChoices) {
  for (RegistrationMetric m :
       {RegistrationMetric::PointToPoint, RegistrationMetric::PointToPlane, RegistrationMetric::Gicp}) {
    RegistrationMetric back = RegistrationMetric::PointToPoint;
    ASSERT_TRUE(fromString(toString(m), back));
    EXPECT_EQ(back, m);
  }
  for (RobustKernel k : {RobustKernel::None, RobustKernel::Huber, RobustKernel::Cauchy}) {
    RobustKernel back = RobustKernel::None;
    ASSERT_TRUE(fromString(toString(k), back));
    EXPECT_EQ(back, k);
  }
  for (NeighborSearch n : {NeighborSearch::KdTree, NeighborSearch::CachedKdTree}) {
    NeighborSearch back = NeighborSearch::KdTree;
    ASSERT_TRUE(fromString(toString(n), back));
    EXPECT_EQ(back, n);
  }
  for (Optimizer o : {Optimizer::GaussNewton, Optimizer::LevenbergMarquardt}) {
    Optimizer back = Optimizer::GaussNewton;
    ASSERT_TRUE(fromString(toString(o), back));
    EXPECT_EQ(back, o);
  }
  EXPECT_STREQ(toString(RegistrationMetric::PointToPlane), "p2plane");
  RegistrationMetric m = RegistrationMetric::Gicp;
  const Status st = fromString("icp", m);
  ASSERT_FALSE(st);
  EXPECT_NE(st.message().find("p2p, p2plane, gicp"), std::string::npos) << st.message();
  EXPECT_EQ(m, RegistrationMetric::Gicp);
}

}  // namespace
}  // namespace tilam

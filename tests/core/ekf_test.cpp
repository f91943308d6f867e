// The pose EKF against its oracles: finite differences for every Jacobian, the closed-form Kalman filter on a
// linear-Gaussian case, and the invariants (symmetric positive definite covariance, wrapped angles).
#include "tilam/core/localization/ekf.h"

#include <cmath>
#include <functional>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/terrain/observability.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

EkfState randomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), yaw(-M_PI, M_PI), tilt(-0.4, 0.4), bias(-0.01, 0.01),
      scale(0.8, 1.2), model_tilt(-0.01, 0.01);
  EkfState s;
  s << pos(rng), pos(rng), pos(rng), yaw(rng), tilt(rng), tilt(rng), bias(rng), bias(rng), bias(rng), scale(rng),
      model_tilt(rng), model_tilt(rng);
  return s;
}

// Symmetric positive definite over the active states; an inactive state (the odometry scale or the model tilt, not
// estimated) has exactly zero variance and covariance.
bool isSymmetricPositiveDefinite(const EkfCovariance& P) {
  if (!P.isApprox(P.transpose(), 1e-12)) return false;
  std::vector<int> active;
  for (int i = 0; i < kEkfStateSize; ++i) {
    if (P(i, i) != 0.0)
      active.push_back(i);
    else if (!P.row(i).isZero(0.0))
      return false;
  }
  Eigen::MatrixXd A(active.size(), active.size());
  for (std::size_t r = 0; r < active.size(); ++r)
    for (std::size_t c = 0; c < active.size(); ++c) A(r, c) = P(active[r], active[c]);
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues().minCoeff() > 0.0;
}

// A smooth analytic terrain: z = a sin(x / L) cos(y / L) + tilt . (x, y), attitude of a point robot on it
// (pitch along the heading, roll across it), with the exact derivatives.
class AnalyticTerrain final : public TerrainModel {
 public:
  explicit AnalyticTerrain(bool predict_yaw = false) : predict_yaw_(predict_yaw) {}

  std::optional<TerrainPrediction> predict(const Eigen::Vector3d& p, double yaw) const override {
    if (std::abs(p.x()) > 50.0 || std::abs(p.y()) > 50.0) return std::nullopt;
    TerrainPrediction out;
    out.has_height = true;
    out.has_yaw = predict_yaw_;
    const double x = p.x(), y = p.y();
    const double sx = std::sin(x / L), cx = std::cos(x / L), sy = std::sin(y / L), cy = std::cos(y / L);
    const double hx = a * cx * cy / L + tx, hy = -a * sx * sy / L + ty;  // gradient
    const double hxx = -a * sx * cy / (L * L), hxy = -a * cx * sy / (L * L), hyy = -a * sx * cy / (L * L);
    const double c = std::cos(yaw), s = std::sin(yaw);
    // Directional slopes along and across the heading: g_f = grad . (c, s), g_l = grad . (-s, c).
    const double gf = hx * c + hy * s, gl = -hx * s + hy * c;
    out.attitude.pitch_rad = -std::atan(gf);
    out.attitude.roll_rad = std::atan(gl);
    out.attitude.yaw_rad = predict_yaw_ ? 0.1 * x : yaw;
    out.z_m = a * sx * cy + tx * x + ty * y;
    const double dpf = -1.0 / (1.0 + gf * gf), drl = 1.0 / (1.0 + gl * gl);
    // Rows yaw, pitch, roll, z; columns x, y, z, yaw.
    out.jacobian.setZero();
    if (predict_yaw_) out.jacobian(0, 0) = 0.1;
    out.jacobian(1, 0) = dpf * (hxx * c + hxy * s);
    out.jacobian(1, 1) = dpf * (hxy * c + hyy * s);
    out.jacobian(1, 3) = dpf * gl;  // d gf / d yaw = -hx s + hy c = gl
    out.jacobian(2, 0) = drl * (-hxx * s + hxy * c);
    out.jacobian(2, 1) = drl * (-hxy * s + hyy * c);
    out.jacobian(2, 3) = drl * (-gf);  // d gl / d yaw = -hx c - hy s = -gf
    out.jacobian(3, 0) = hx;
    out.jacobian(3, 1) = hy;
    out.sigma << 0.001, 0.002, 0.003, 0.01;
    return out;
  }
  std::string_view kind() const override { return "analytic"; }

 private:
  static constexpr double a = 0.4, L = 2.0, tx = 0.15, ty = -0.05;
  bool predict_yaw_;
};

// A terrain whose constraint is linear in the state: pitch = p0 + p1 x, roll = r0 + r1 y, z = z0 + z1 x + z2 y.
class PlanarTerrain final : public TerrainModel {
 public:
  std::optional<TerrainPrediction> predict(const Eigen::Vector3d& p, double) const override {
    TerrainPrediction out;
    out.has_height = true;
    out.attitude.pitch_rad = 0.01 + 0.02 * p.x();
    out.attitude.roll_rad = -0.02 + 0.03 * p.y();
    out.z_m = 0.1 + 0.2 * p.x() - 0.1 * p.y();
    out.jacobian.setZero();
    out.jacobian(1, 0) = 0.02;
    out.jacobian(2, 1) = 0.03;
    out.jacobian(3, 0) = 0.2;
    out.jacobian(3, 1) = -0.1;
    out.sigma << 0.0, 0.003, 0.003, 0.02;
    return out;
  }
  std::string_view kind() const override { return "planar"; }
};

TEST(Ekf, PredictJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> speed(-0.5, 0.5), rate(-0.5, 0.5);
  for (int trial = 0; trial < 200; ++trial) {
    const EkfState s = randomState(rng);
    const double v = speed(rng), dt = 0.1;
    const Eigen::Vector3d w(rate(rng), rate(rng), rate(rng));
    const EkfCovariance F = PoseEkf::predictJacobian(s, v, w, dt);
    for (int j = 0; j < kEkfStateSize; ++j) {
      const double h = 1e-6;
      EkfState plus = s, minus = s;
      plus[j] += h;
      minus[j] -= h;
      EkfState diff = PoseEkf::predictState(plus, v, w, dt) - PoseEkf::predictState(minus, v, w, dt);
      for (int i = kStateYaw; i <= kStateRoll; ++i) diff[i] = wrapAngle(diff[i]);
      const EkfState numeric = diff / (2.0 * h);
      EXPECT_LT((F.col(j) - numeric).norm(), 1e-7) << "column " << j << " trial " << trial;
    }
  }
}

TEST(Ekf, PredictionIsTheBodyMotionOfEquationTen) {
  // Oracle: the rotation as Eigen's AngleAxis product, moved along its x axis, and turned by the body rates.
  std::mt19937 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    EkfState s = randomState(rng);
    const Eigen::Vector3d bias = s.segment<3>(kStateBiasX);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(s[kStateYaw], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(s[kStatePitch], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(s[kStateRoll], Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const double v = 0.1, dt = 1e-4;
    const Eigen::Vector3d w(0.3, -0.2, 0.5);
    const EkfState next = PoseEkf::predictState(s, v, w, dt);
    EXPECT_LT((next.head<3>() - (s.head<3>() + dt * s[kStateScale] * v * R.col(0))).norm(), 1e-15);
    // After dt the attitude is R Exp((w - b) dt) to first order in dt; the biases do not change.
    const Eigen::Vector3d true_rate = w - bias;
    const Eigen::Matrix3d expected =
        R * Eigen::AngleAxisd(true_rate.norm() * dt, true_rate.normalized()).toRotationMatrix();
    const Eigen::Matrix3d got = poseFromState(next.head<6>()).linear();
    EXPECT_LT((got - expected).norm(), 1e-6) << trial;
    EXPECT_EQ(next.segment<3>(kStateBiasX), bias);
    EXPECT_EQ(next[kStateScale], s[kStateScale]);
  }
}

// The odometry-scale state: a drive along x at 0.1 m/s whose encoders read 10 % fast (true q = 1 / 1.1), with a
// pose measurement (1 cm) every 20 s. Estimating q learns it from the measurements and drifts less between them.
struct ScaleRun {
  double q = 1.0;
  double final_error_m = 0.0;  // |x - truth| 30 s after the last measurement
  double q_sigma = 0.0;
};

ScaleRun driveWithFastEncoders(bool estimate) {
  EkfSettings settings;
  settings.estimate_odometry_scale = estimate;
  settings.slip_fraction = 0.1;
  settings.slip_correlation_time_s = 1000.0;  // a persistent slip (soil), as the model assumes
  PoseEkf ekf(Vector6d::Zero(), Matrix6d::Identity() * 1e-6, settings);
  const double v_true = 0.1, dt = 0.1;
  double x_true = 0.0;
  for (int k = 1; k <= 1500; ++k) {  // 150 s
    x_true += v_true * dt;
    ekf.predict(1.1 * v_true, Eigen::Vector3d::Zero(), dt);
    ekf.updateAttitude({0.0, 0.0, 0.0});
    if (k % 200 == 0 && k <= 1200) {
      Vector6d pose = Vector6d::Zero();
      pose[kStateX] = x_true;
      ekf.updatePose(poseFromState(pose), Matrix6d::Identity() * 1e-4);
    }
  }
  return {ekf.state()[kStateScale], std::abs(ekf.state()[kStateX] - x_true),
          std::sqrt(ekf.covariance()(kStateScale, kStateScale))};
}

TEST(EkfScale, LearnsTheEncoderScaleFromPoseMeasurementsAndDriftsLess) {
  const ScaleRun with = driveWithFastEncoders(true);
  const ScaleRun without = driveWithFastEncoders(false);
  EXPECT_NEAR(with.q, 1.0 / 1.1, 0.01);
  // Known to ~0.005 at the last measurement; 30 s of the process (tau 1000 s) add 0.1 sqrt(2 * 30 / 1000).
  EXPECT_LT(with.q_sigma, 0.03);
  EXPECT_GT(with.q_sigma, 0.1 * std::sqrt(2.0 * 30.0 / 1000.0) * 0.95);
  // 30 s at 0.1 m/s with 10 % slip: 0.3 m of encoder error. Learned, it is gone to within a centimetre or two;
  // not learned, it all shows.
  EXPECT_NEAR(without.final_error_m, 0.3 / 1.1 * 1.0, 0.03);
  EXPECT_LT(with.final_error_m, 0.03);
  EXPECT_EQ(without.q, 1.0);
  EXPECT_EQ(without.q_sigma, 0.0);
}

TEST(EkfScale, RelaxesToOneAtTheSlipsCorrelationTimeWhileStanding) {
  // Closed form of the Gauss-Markov process: E[q - 1] decays as exp(-t / tau), Var stays sigma^2 when it starts
  // there (no measurement informs q while the robot stands).
  EkfSettings settings;
  settings.estimate_odometry_scale = true;
  settings.slip_fraction = 0.05;
  settings.slip_correlation_time_s = 20.0;
  PoseEkf ekf(Vector6d::Zero(), Matrix6d::Identity() * 1e-6, settings);
  // Move q by driving with a pose measurement that says the robot went 5 % less far than the encoders.
  for (int k = 1; k <= 100; ++k) ekf.predict(0.1, Eigen::Vector3d::Zero(), 0.1);
  Vector6d pose = Vector6d::Zero();
  pose[kStateX] = 0.95;
  ekf.updatePose(poseFromState(pose), Matrix6d::Identity() * 1e-6);
  const double q0 = ekf.state()[kStateScale];
  ASSERT_LT(q0, 0.99);
  const double var0 = ekf.covariance()(kStateScale, kStateScale);
  for (int k = 1; k <= 200; ++k) ekf.predict(0.0, Eigen::Vector3d::Zero(), 0.1);  // 20 s standing
  const double decay = std::exp(-1.0);
  EXPECT_NEAR(ekf.state()[kStateScale] - 1.0, (q0 - 1.0) * decay, 1e-12);
  EXPECT_NEAR(ekf.covariance()(kStateScale, kStateScale), var0 * decay * decay + 0.05 * 0.05 * (1.0 - decay * decay),
              1e-12);
}

TEST(Ekf, TerrainConstraintJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  const PoseEkf ekf(Vector6d::Zero(), Matrix6d::Identity(), EkfSettings{});
  for (bool with_yaw : {false, true}) {
    const AnalyticTerrain terrain(with_yaw);
    for (int trial = 0; trial < 100; ++trial) {
      const EkfState s = randomState(rng);
      const Eigen::Vector3d anchor = 3.0 * Eigen::Vector3d::Random();  // the model tilt's pivot
      const auto constraint = [&](const EkfState& x) {
        return PoseEkf::terrainConstraint(x, terrain, ekf.settings(), anchor);
      };
      const auto c = constraint(s);
      ASSERT_TRUE(c);
      ASSERT_EQ(c->residual.size(), with_yaw ? 4 : 3);
      for (int j = 0; j < kEkfStateSize; ++j) {
        const double h = 1e-6;
        EkfState plus = s, minus = s;
        plus[j] += h;
        minus[j] -= h;
        const Eigen::VectorXd numeric = (constraint(plus)->residual - constraint(minus)->residual) / (2.0 * h);
        EXPECT_LT((c->jacobian.col(j) - numeric).norm(), 1e-6) << "column " << j << " yaw " << with_yaw;
      }
    }
  }
}

TEST(Ekf, AnalyticTerrainJacobianItselfMatchesFiniteDifferences) {
  // The mock above is an oracle only if its own derivatives are right.
  const AnalyticTerrain terrain(true);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), yaw(-M_PI, M_PI);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector4d q(pos(rng), pos(rng), pos(rng), yaw(rng));
    const TerrainPrediction p = *terrain.predict(q.head<3>(), q[3]);
    auto values = [&](const Eigen::Vector4d& at) {
      const TerrainPrediction r = *terrain.predict(at.head<3>(), at[3]);
      return Eigen::Vector4d(r.attitude.yaw_rad, r.attitude.pitch_rad, r.attitude.roll_rad, r.z_m);
    };
    for (int j = 0; j < 4; ++j) {
      Eigen::Vector4d plus = q, minus = q;
      plus[j] += 1e-6;
      minus[j] -= 1e-6;
      EXPECT_LT((p.jacobian.col(j) - (values(plus) - values(minus)) / 2e-6).norm(), 1e-6);
    }
  }
}

// The closed-form Kalman filter: x+ = x + K (z - H x), P+ = (I - K H) P, K = P H^T (H P H^T + R)^-1.
struct LinearKalman {
  EkfState x;
  EkfCovariance P;
  void update(const Eigen::VectorXd& z, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) {
    const Eigen::MatrixXd K = P * H.transpose() * (H * P * H.transpose() + R).inverse();
    x = x + K * (z - H * x);
    P = (EkfCovariance::Identity() - K * H) * P;
  }
};

TEST(Ekf, LinearGaussianCaseEqualsTheClosedFormKalmanFilter) {
  // Standing still (v = 0, w = 0) with gyro biases pinned at 0 (prior sigma 1e-9 rad/s, no walk): F = I to
  // within 1e-10, and every measurement is linear in the state: attitude (H = selection), a planar terrain
  // constraint, and poses. The EKF must reproduce the textbook recursion P = P + Q, then the updates.
  EkfSettings settings;
  settings.terrain_update_spacing_m = 0.0;
  settings.terrain_gate_chi2 = 1e9;
  settings.rate_bias_rad_s = 1e-9;
  settings.rate_bias_walk_rad_s_sqrt_s = 0.0;
  Vector6d s0;
  s0 << 0.3, -0.2, 0.1, 0.05, 0.02, -0.01;
  Matrix6d P0 = Matrix6d::Identity() * 0.04;
  P0(0, 1) = P0(1, 0) = 0.01;
  PoseEkf ekf(s0, P0, settings);
  LinearKalman kf{ekf.state(), ekf.covariance()};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  const PlanarTerrain terrain;
  for (int step = 0; step < 40; ++step) {
    const double dt = 0.1;
    ekf.predict(0.0, Eigen::Vector3d::Zero(), dt);
    kf.P += ekf.processNoise(kf.x, 0.0, dt);  // F = I; the same Q (it depends on the attitude only)

    const EulerZYX m{0.05 + 0.003 * noise(rng), 0.02 + 0.003 * noise(rng), -0.01 + 0.003 * noise(rng)};
    ekf.updateAttitude(m);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, kEkfStateSize);
    H(0, kStateYaw) = H(1, kStatePitch) = H(2, kStateRoll) = 1.0;
    kf.update(Eigen::Vector3d(m.yaw_rad, m.pitch_rad, m.roll_rad), H,
              Eigen::MatrixXd::Identity(3, 3) * settings.attitude_noise_rad * settings.attitude_noise_rad);

    ASSERT_EQ(ekf.updateTerrain(terrain), TerrainUpdateOutcome::Applied);
    // r(s) = (pitch - 0.01 - 0.02 x, roll + 0.02 - 0.03 y, z - 0.1 - 0.2 x + 0.1 y) = H s - b, measured 0.
    Eigen::MatrixXd Ht = Eigen::MatrixXd::Zero(3, kEkfStateSize);
    Ht(0, kStatePitch) = 1.0, Ht(0, kStateX) = -0.02;
    Ht(1, kStateRoll) = 1.0, Ht(1, kStateY) = -0.03;
    Ht(2, kStateZ) = 1.0, Ht(2, kStateX) = -0.2, Ht(2, kStateY) = 0.1;
    const Eigen::Vector3d b(0.01, -0.02, 0.1);
    const double ta = settings.terrain_min_angle_sigma_rad, th = settings.terrain_min_height_sigma_m;
    const Eigen::Vector3d r2(0.003 * 0.003 + ta * ta, 0.003 * 0.003 + ta * ta, 0.02 * 0.02 + th * th);
    kf.update(b, Ht, r2.asDiagonal().toDenseMatrix());

    if (step % 10 == 9) {
      Vector6d pose;
      pose << 0.01 * noise(rng), 0.01 * noise(rng), 0.1, 0.05, 0.02, -0.01;
      Matrix6d R = Matrix6d::Identity() * 1e-4;
      ekf.updatePose(poseFromState(pose), R);
      for (int i = 0; i < 3; ++i)
        R(i, i) += settings.icp_min_translation_sigma_m * settings.icp_min_translation_sigma_m;
      for (int i = 3; i < 6; ++i) R(i, i) += settings.icp_min_rotation_sigma_rad * settings.icp_min_rotation_sigma_rad;
      kf.update(stateFromPose(poseFromState(pose)), Eigen::MatrixXd::Identity(6, kEkfStateSize), R);
    }
    ASSERT_LT((ekf.state() - kf.x).norm(), 1e-9) << "step " << step;
    ASSERT_LT((ekf.covariance() - kf.P).norm(), 1e-9 * kf.P.norm()) << "step " << step;
  }
}

TEST(Ekf, CovarianceStaysSymmetricPositiveDefiniteAndAnglesWrap) {
  EkfSettings settings;
  Vector6d s0;
  s0 << 0.0, 0.0, 0.0, M_PI - 0.01, 0.1, -0.1;
  PoseEkf ekf(s0, Matrix6d::Identity() * 1e-4, settings);
  const AnalyticTerrain terrain;
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    ekf.predict(0.1, Eigen::Vector3d(0.0, 0.0, 0.05 + 0.01 * noise(rng)), 0.1);
    const EkfState& s = ekf.state();
    ekf.updateAttitude({wrapAngle(s[kStateYaw] + 0.003 * noise(rng)), s[kStatePitch], s[kStateRoll]});
    (void)ekf.updateTerrain(terrain);
    ASSERT_TRUE(isSymmetricPositiveDefinite(ekf.covariance())) << k;
    ASSERT_GT(ekf.state()[kStateYaw], -M_PI);
    ASSERT_LE(ekf.state()[kStateYaw], M_PI);
  }
  // A yaw measurement across the +-pi seam pulls the short way: the innovation is +0.02 rad (not 0.02 - 2 pi),
  // so the scalar Kalman update moves yaw from pi - 0.01 by K 0.02 with K = P / (P + R), across +pi, and the
  // state wraps to -pi - 0.01 + K 0.02 (negative, just inside -pi). The long way (innovation 0.02 - 2 pi) would
  // give pi - 0.01 - K (2 pi - 0.02), about -3.124 rad, 7.6 mrad off; an unwrapped state would stay above +pi.
  const double p_yaw = 1e-2, r_yaw = settings.attitude_noise_rad * settings.attitude_noise_rad;
  PoseEkf seam((Vector6d() << 0, 0, 0, M_PI - 0.01, 0, 0).finished(), Matrix6d::Identity() * p_yaw, settings);
  seam.updateAttitude({-M_PI + 0.01, 0.0, 0.0});
  const double gain = p_yaw / (p_yaw + r_yaw);
  const double yaw = seam.state()[kStateYaw];
  EXPECT_LT(yaw, 0.0) << "the update crossed +pi and must wrap to the negative side";
  EXPECT_NEAR(yaw, -M_PI - 0.01 + gain * 0.02, 1e-12);
  EXPECT_NEAR(seam.state()[kStatePitch], 0.0, 1e-15);
  EXPECT_NEAR(seam.state()[kStateRoll], 0.0, 1e-15);
}

TEST(Ekf, TerrainConstraintIsSpacedByTravelAndGated) {
  EkfSettings settings;
  settings.terrain_update_spacing_m = 0.05;
  const AnalyticTerrain terrain;
  // Start on the terrain: attitude and height as the model predicts them at the origin.
  const TerrainPrediction start = *terrain.predict(Eigen::Vector3d::Zero(), 0.0);
  Vector6d s0;
  s0 << 0.0, 0.0, start.z_m, 0.0, start.attitude.pitch_rad, start.attitude.roll_rad;
  PoseEkf ekf(s0, Matrix6d::Identity() * 1e-4, settings);
  EXPECT_EQ(ekf.updateTerrain(terrain), TerrainUpdateOutcome::Applied);
  EXPECT_EQ(ekf.updateTerrain(terrain), TerrainUpdateOutcome::NotDue);  // standing: the same place
  ekf.predict(0.1, Eigen::Vector3d::Zero(), 0.6);                       // 6 cm
  EXPECT_EQ(ekf.updateTerrain(terrain), TerrainUpdateOutcome::Applied);
  ekf.beginTerrainModel(Eigen::Vector3d::Zero());
  // A state whose attitude contradicts the model by 30 deg with a tight covariance is gated out.
  Vector6d wrong = Vector6d::Zero();
  wrong[kStatePitch] = 30.0 * kDeg;
  PoseEkf tight(wrong, Matrix6d::Identity() * 1e-8, settings);
  EXPECT_EQ(tight.updateTerrain(terrain), TerrainUpdateOutcome::Gated);
  PoseEkf far((Vector6d() << 100, 0, 0, 0, 0, 0).finished(), Matrix6d::Identity(), settings);
  EXPECT_EQ(far.updateTerrain(terrain), TerrainUpdateOutcome::NotCovered);
}

TEST(Ekf, TerrainConstraintRecoversAnInitialPositionError) {
  // On curved terrain, a robot standing still with a 0.2 m initial error in x, y and z: the IMU attitude
  // against the model pulls the state back while it drives.
  EkfSettings settings;
  settings.terrain_update_spacing_m = 0.0;
  const AnalyticTerrain terrain;
  const double x_true = 0.7, y_true = -0.4, yaw = 0.3;
  const TerrainPrediction truth = *terrain.predict({x_true, y_true, 0.0}, yaw);
  Vector6d s0;
  s0 << x_true + 0.2, y_true + 0.2, truth.z_m + 0.2, yaw, truth.attitude.pitch_rad, truth.attitude.roll_rad;
  PoseEkf ekf(s0, Matrix6d::Identity() * 0.04, settings);
  for (int k = 0; k < 100; ++k) {
    ekf.updateAttitude(truth.attitude);
    ASSERT_EQ(ekf.updateTerrain(terrain), TerrainUpdateOutcome::Applied) << k;
  }
  const Eigen::Vector3d error = ekf.state().head<3>() - Eigen::Vector3d(x_true, y_true, truth.z_m);
  EXPECT_LT(error.norm(), 0.02) << error.transpose();
}

TEST(Ekf, GyroBiasIsLearnedWhileStandingAndTheAttitudeStaysUnbiased) {
  // Standing (as during a scan): the gyro reads only its bias and noise, the IMU attitude is constant. The
  // bias states must converge to the bias, so that the attitude does not drift away from the IMU's.
  EkfSettings settings;
  const Eigen::Vector3d bias(0.0012, -0.0008, 0.0015);
  Vector6d s0;
  s0 << 0.0, 0.0, 0.0, 0.4, -0.15, 0.05;
  PoseEkf ekf(s0, Matrix6d::Identity() * 1e-4, settings);
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {  // 100 s at 10 Hz
    const Eigen::Vector3d w = bias + settings.rate_noise_rad_s * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    ekf.predict(0.0, w, 0.1);
    ekf.updateAttitude({0.4 + settings.attitude_noise_rad * noise(rng),
                        -0.15 + settings.attitude_noise_rad * noise(rng),
                        0.05 + settings.attitude_noise_rad * noise(rng)});
  }
  // The gyro's bias sits in its own rows (about the body axes); the filter's error must be well below the bias.
  EXPECT_LT((ekf.state().segment<3>(kStateBiasX) - bias).norm(), 0.0002) << ekf.state().transpose();
  EXPECT_LT(std::abs(ekf.state()[kStatePitch] + 0.15), 0.001);
}

TEST(Ekf, BadInputsAreRejected) {
  EkfSettings bad;
  bad.attitude_noise_rad = 0.0;
  EXPECT_FALSE(bad.validate());
  EXPECT_NE(bad.validate().message().find("attitude_noise_rad"), std::string::npos);
  EXPECT_THROW(PoseEkf(Vector6d::Zero(), Matrix6d::Identity(), bad), std::invalid_argument);
  EXPECT_THROW(PoseEkf(Vector6d::Zero(), -Matrix6d::Identity(), EkfSettings{}), std::invalid_argument);
  PoseEkf ekf(Vector6d::Zero(), Matrix6d::Identity(), EkfSettings{});
  EXPECT_THROW(ekf.predict(0.1, Eigen::Vector3d::Zero(), -0.1), std::invalid_argument);
}

TEST(Ekf, RegistrationCovarianceMapsThroughTheLaserMount) {
  // Oracle: finite differences of the state of T_W_L Exp(delta) T_L_B with respect to delta.
  RegistrationResult r;
  Eigen::Isometry3d T_W_L = poseFromState((Vector6d() << 2.0, -1.0, 0.6, 0.7, -0.1, 0.05).finished());
  r.T_target_source = T_W_L;
  Eigen::Isometry3d T_B_L = Eigen::Isometry3d::Identity();
  T_B_L.translation() = Eigen::Vector3d(0.075, 0.0, 0.5);
  T_B_L.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = n(rng);
  r.information = A * A.transpose() + Matrix6d::Identity();
  r.num_inliers = 106;
  r.final_cost = 100.0;  // scale (final_cost / (n - 6)) = 1
  const std::optional<Matrix6d> cov = stateCovarianceFromRegistration(r, T_B_L);
  ASSERT_TRUE(cov);
  auto stateOf = [&](const Vector6d& delta) {
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w = delta.head<3>();
    if (w.norm() > 0) E.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    E.translation() = delta.tail<3>();  // first order in delta is all the Jacobian needs
    return stateFromPose(T_W_L * E * T_B_L.inverse());
  };
  Matrix6d J;
  for (int j = 0; j < 6; ++j) {
    Vector6d plus = Vector6d::Zero(), minus = Vector6d::Zero();
    plus[j] = 1e-6;
    minus[j] = -1e-6;
    J.col(j) = (stateOf(plus) - stateOf(minus)) / 2e-6;
  }
  const Matrix6d expected = J * r.information.inverse() * J.transpose();
  EXPECT_LT((*cov - expected).norm(), 1e-6 * expected.norm());
  // The registration's own minimum is the least that leaves final_cost / (n - 6) a residual degree of freedom.
  r.num_inliers = kMinRegistrationInliers;
  EXPECT_TRUE(stateCovarianceFromRegistration(r, T_B_L));
  r.num_inliers = kMinRegistrationInliers - 1;
  EXPECT_FALSE(stateCovarianceFromRegistration(r, T_B_L));
}

// --- Observability of position from the terrain (terrain/observability.h) ---

// The closed form of AnalyticTerrain's information: a point robot with pitch = -atan(grad . h) and
// roll = atan(grad . l) has d pitch / d(x, y) = -H h / (1 + (grad . h)^2) and d roll / d(x, y) = H l / (1 +
// (grad . l)^2), H the Hessian of z = a sin(x / L) cos(y / L) + tilt . (x, y), with the EKF's noise: the mock's
// sigmas (pitch 0.002, roll 0.003) plus the floor in quadrature.
TEST(Observability, AnalyticTerrainMatchesTheClosedFormOfItsDerivatives) {
  const double a = 0.4, L = 2.0, tx = 0.15, ty = -0.05;  // AnalyticTerrain's constants
  const AnalyticTerrain terrain;
  EkfSettings settings;
  settings.terrain_min_angle_sigma_rad = 0.004;
  const double rp = 0.002 * 0.002 + 0.004 * 0.004, rr = 0.003 * 0.003 + 0.004 * 0.004;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-6.0, 6.0), yaw(-M_PI, M_PI);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d p(pos(rng), pos(rng));
    const double psi = yaw(rng);
    const double sx = std::sin(p.x() / L), cx = std::cos(p.x() / L), sy = std::sin(p.y() / L), cy = std::cos(p.y() / L);
    const Eigen::Vector2d grad(a * cx * cy / L + tx, -a * sx * sy / L + ty);
    Eigen::Matrix2d H;
    H << -a * sx * cy / (L * L), -a * cx * sy / (L * L), -a * cx * sy / (L * L), -a * sx * cy / (L * L);
    const Eigen::Vector2d h(std::cos(psi), std::sin(psi)), l(-std::sin(psi), std::cos(psi));
    const Eigen::Vector2d dpitch = -H * h / (1.0 + std::pow(grad.dot(h), 2));
    const Eigen::Vector2d droll = H * l / (1.0 + std::pow(grad.dot(l), 2));
    const Eigen::Matrix2d expected = dpitch * dpitch.transpose() / rp + droll * droll.transpose() / rr;
    const auto o = terrainObservability(terrain, p, psi, settings);
    ASSERT_TRUE(o);
    EXPECT_LT((o->information - expected).norm(), 1e-9 * expected.norm() + 1e-9) << "trial " << trial;
    EXPECT_NEAR(o->along_information, h.dot(expected * h), 1e-9 * expected.norm() + 1e-9);
    EXPECT_NEAR(o->along_sigma_m, 1.0 / std::sqrt(h.dot(expected * h)), 1e-6 * o->along_sigma_m);
    // The eigen-decomposition reassembles I.
    const Eigen::Matrix2d V = o->eigenvectors;
    EXPECT_LT((V * o->eigenvalues.asDiagonal() * V.transpose() - o->information).norm(), 1e-9 * expected.norm());
    EXPECT_LE(o->eigenvalues[0], o->eigenvalues[1]);
  }
  // The floor is part of the noise: a larger one gives less information, by exactly the noise ratio here.
  EkfSettings loose = settings;
  loose.terrain_min_angle_sigma_rad = 0.04;
  const auto tight = terrainObservability(terrain, {1.0, 2.0}, 0.3, settings);
  const auto wide = terrainObservability(terrain, {1.0, 2.0}, 0.3, loose);
  ASSERT_TRUE(tight && wide);
  EXPECT_LT(wide->along_information, 0.02 * tight->along_information);
  EXPECT_FALSE(terrainObservability(terrain, {60.0, 0.0}, 0.0, settings));  // outside the mock's area
}

// A surface model on stored grid data z = f(x, y), every node measured with the given slope sigma.
SurfaceTerrainModel gridModel(const std::function<double(double, double)>& f, double slope_sigma_rad) {
  SurfaceTerrainGrid g;
  g.origin_W = {-10.0, -10.0};
  g.cell_size_m = 0.5;
  g.nx = g.ny = 41;
  const std::size_t n = g.size();
  g.height_m.resize(n);
  g.state.assign(n, TerrainNodeState::Measured);
  g.fit_rms_m.assign(n, 0.01);
  g.point_count.assign(n, 50);
  g.height_sigma_m.assign(n, 0.005);
  g.slope_sigma_rad.assign(n, slope_sigma_rad);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const Eigen::Vector2d p = g.nodePosition(i, j);
      g.height_m[g.index(i, j)] = f(p.x(), p.y());
    }
  auto model = SurfaceTerrainModel::fromGrid(std::move(g), RobotGeometry{}, SurfaceTerrainSettings{});
  EXPECT_TRUE(model) << model.message();
  return std::move(model).value();
}

TEST(Observability, APlaneTellsNothing) {
  // A constant slope gives the same attitude everywhere: zero information, infinite sigmas, the map too.
  const SurfaceTerrainModel plane = gridModel([](double x, double y) { return 0.17 * x - 0.08 * y + 1.0; }, 0.002);
  const EkfSettings settings;
  for (double yaw : {0.0, 0.7, 2.0, -2.5}) {
    const auto o = terrainObservability(plane, {1.3, -2.1}, yaw, settings);
    ASSERT_TRUE(o);
    EXPECT_LT(o->information.norm(), 1e-12);
    EXPECT_TRUE(std::isinf(o->along_sigma_m));
    EXPECT_TRUE(std::isinf(o->across_sigma_m));
    EXPECT_TRUE(std::isinf(o->along_marginal_sigma_m));
  }
  const ObservabilityMap map = observabilityMap(
      plane, [](const Eigen::Vector2d&) { return 0.4; }, settings, 8);
  ASSERT_EQ(map.size(), plane.grid().size());
  std::size_t covered = 0;
  for (std::size_t k = 0; k < map.size(); ++k) {
    if (std::isnan(map.along_information[k])) continue;
    ++covered;
    EXPECT_LT(map.best_along_information[k], 1e-12);
  }
  EXPECT_GT(covered, map.size() / 2);
}

// The surface model's footprint on a quadratic z = g0 . p + p^T H p / 2: the least-squares plane through the
// 3 x 3 samples has the gradient at the footprint's centre c = p + (l/2) h (the quadratic terms are even about it
// or orthogonal to the plane's columns), so c1 = grad(c) . h, c2 = grad(c) . l, pitch = -atan(c1),
// roll = atan(c2 cos(pitch)), and d grad(c) / d p = H.
TEST(Observability, SurfaceModelOnAQuadraticMatchesTheFootprintClosedForm) {
  const Eigen::Vector2d g0(0.12, -0.05);
  Eigen::Matrix2d H;
  H << 0.06, 0.02, 0.02, -0.03;
  const SurfaceTerrainModel model = gridModel(
      [&](double x, double y) {
        const Eigen::Vector2d p(x, y);
        return g0.dot(p) + 0.5 * p.dot(H * p);
      },
      0.003);
  const EkfSettings settings;
  const double r = 0.003 * 0.003 + settings.terrain_min_angle_sigma_rad * settings.terrain_min_angle_sigma_rad;
  const double l_half = RobotGeometry{}.footprint_length_m / 2.0;
  for (double yaw : {0.0, 0.5, 1.6, -2.2}) {
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(0.3, -0.4), Eigen::Vector2d(-3.1, 2.7), Eigen::Vector2d(4.0, 1.0)}) {
      const Eigen::Vector2d h(std::cos(yaw), std::sin(yaw)), l(-h.y(), h.x());
      const Eigen::Vector2d grad = g0 + H * (p + l_half * h);
      const double c1 = grad.dot(h), c2 = grad.dot(l);
      const double pitch = -std::atan(c1);
      const Eigen::Vector2d dpitch = -H * h / (1.0 + c1 * c1);
      const double cp = std::cos(pitch);
      const Eigen::Vector2d droll = (cp * H * l - c2 * std::sin(pitch) * dpitch) / (1.0 + std::pow(c2 * cp, 2));
      const Eigen::Matrix2d expected = (dpitch * dpitch.transpose() + droll * droll.transpose()) / r;
      const auto o = terrainObservability(model, p, yaw, settings);
      ASSERT_TRUE(o);
      EXPECT_LT((o->information - expected).norm(), 1e-6 * expected.norm()) << "yaw " << yaw << " at " << p.transpose();
    }
  }
}

TEST(Observability, RotatingTheHeadingRotatesTheSplitConsistently) {
  // Decomposition alone: the along information at yaw + 90 deg is the across information at yaw, along + across
  // is the trace whatever the heading, and the eigenvalues do not depend on it.
  Eigen::Matrix2d I;
  I << 900.0, 300.0, 300.0, 200.0;
  for (double yaw = -3.0; yaw < 3.2; yaw += 0.37) {
    const TerrainObservability a = decomposeInformation(I, yaw), b = decomposeInformation(I, yaw + M_PI / 2.0);
    EXPECT_NEAR(b.along_information, a.across_information, 1e-9);
    EXPECT_NEAR(b.across_information, a.along_information, 1e-9);
    EXPECT_NEAR(a.along_information + a.across_information, I.trace(), 1e-9);
    EXPECT_LT((a.eigenvalues - decomposeInformation(I, 0.0).eigenvalues).norm(), 1e-9);
    // The marginal sigma (cross-track free) is never below the conditional one.
    EXPECT_GE(a.along_marginal_sigma_m, a.along_sigma_m - 1e-12);
  }
  // A rotationally symmetric surface (z = k r^2): turning both the position and the heading about the axis gives
  // the same along/across split, and the information matrix turns with them (I' = Q I Q^T).
  const SurfaceTerrainModel bowl = gridModel([](double x, double y) { return 0.02 * (x * x + y * y); }, 0.002);
  const EkfSettings settings;
  const Eigen::Vector2d p(2.5, 1.0);
  const double yaw = 0.3;
  const auto o = terrainObservability(bowl, p, yaw, settings);
  ASSERT_TRUE(o);
  for (double turn : {0.4, 1.3, 2.9, -1.9}) {
    const Eigen::Matrix2d Q = Eigen::Rotation2Dd(turn).toRotationMatrix();
    const auto r = terrainObservability(bowl, Q * p, yaw + turn, settings);
    ASSERT_TRUE(r);
    EXPECT_NEAR(r->along_information, o->along_information, 1e-6 * o->information.norm()) << turn;
    EXPECT_NEAR(r->across_information, o->across_information, 1e-6 * o->information.norm()) << turn;
    EXPECT_LT((r->information - Q * o->information * Q.transpose()).norm(), 1e-6 * o->information.norm()) << turn;
  }
}

// ---------------------------------------------------------------------------------------------------------
// The model-tilt states (EkfSettings::estimate_model_tilt).

// f rotated by the small rotation R about the anchor a, as a height function: the point (u, v, f(u, v)) goes to
// a + R ((u, v, f) - a); the height at (x, y) is that of the point whose image lands there (fixed point).
double rotatedHeight(const std::function<double(double, double)>& f, const Eigen::Matrix3d& R, const Eigen::Vector3d& a,
                     double x, double y) {
  Eigen::Vector2d uv(x, y);
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
  for (int i = 0; i < 30; ++i) {
    q = a + R * (Eigen::Vector3d(uv.x(), uv.y(), f(uv.x(), uv.y())) - a);
    uv += Eigen::Vector2d(x, y) - q.head<2>();
  }
  return q.z();
}

double rollingHills(double x, double y) { return 0.2 * std::sin(x / 2.5) * std::cos(y / 3.0) + 0.05 * x; }

Eigen::Matrix3d tiltRotation(const Eigen::Vector2d& t) {
  return (Eigen::AngleAxisd(t.x(), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(t.y(), Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

TEST(EkfTilt, TheTiltStatesUndoAModelFittedToARotatedSurface) {
  // The oracle: a model built from the surface physically rotated by t about the anchor. At the true state, the
  // constraint of the rotated model with the tilt states set to t must be what the true model's is (zero), while
  // with the tilt states at zero it shows the whole tilt.
  const Eigen::Vector2d t(0.003, -0.002);  // 0.17 and 0.11 deg
  const Eigen::Vector3d anchor(0.5, -0.3, rollingHills(0.5, -0.3));
  const Eigen::Matrix3d R = tiltRotation(t);
  const SurfaceTerrainModel truth = gridModel(rollingHills, 0.002);
  const SurfaceTerrainModel tilted =
      gridModel([&](double x, double y) { return rotatedHeight(rollingHills, R, anchor, x, y); }, 0.002);
  EkfSettings settings;
  settings.estimate_model_tilt = true;
  for (double yaw : {0.0, 0.8, 2.1, -1.3}) {
    for (const Eigen::Vector2d& p :
         {Eigen::Vector2d(1.2, 0.4), Eigen::Vector2d(-4.0, 3.0), Eigen::Vector2d(5.5, -6.0)}) {
      const TerrainPrediction at = *truth.predict({p.x(), p.y(), 0.0}, yaw);
      EkfState s = EkfState::Zero();
      s << p.x(), p.y(), at.z_m, yaw, at.attitude.pitch_rad, at.attitude.roll_rad, 0.0, 0.0, 0.0, 1.0, t.x(), t.y();
      EkfState untilted = s;
      untilted.segment<2>(kStateTiltX).setZero();
      const auto with = PoseEkf::terrainConstraint(s, tilted, settings, anchor);
      const auto without = PoseEkf::terrainConstraint(untilted, tilted, settings, anchor);
      const auto reference = PoseEkf::terrainConstraint(untilted, truth, settings, anchor);
      ASSERT_TRUE(with && without && reference);
      // Rows pitch, roll, z. The whole tilt shows without the states: G t and the anchor's lever arm.
      const Eigen::Vector2d whole = PoseEkf::tiltToAttitude(yaw) * t;
      EXPECT_NEAR(without->residual[0] - reference->residual[0], -whole[0], 0.05 * whole.norm());
      EXPECT_NEAR(without->residual[1] - reference->residual[1], -whole[1], 0.05 * whole.norm());
      const double lever = t.x() * (p.y() - anchor.y()) - t.y() * (p.x() - anchor.x());
      EXPECT_NEAR(without->residual[2] - reference->residual[2], -lever, 0.05 * std::abs(lever) + 2e-4);
      // With them, the rotated model says what the true one says, to the small-angle approximation (the roll row
      // is off by 1 / cos(pitch), under 1 % here) and the grids' interpolation.
      EXPECT_LT(std::abs(with->residual[0] - reference->residual[0]), 0.05 * whole.norm())
          << yaw << " " << p.transpose();
      EXPECT_LT(std::abs(with->residual[1] - reference->residual[1]), 0.05 * whole.norm())
          << yaw << " " << p.transpose();
      EXPECT_LT(std::abs(with->residual[2] - reference->residual[2]), 0.05 * std::abs(lever) + 2e-4);
    }
  }
}

TEST(EkfTilt, ANewModelStartsItsTiltFromTheScanPosesAttitudeCovarianceAtTheNextPrediction) {
  EkfSettings settings;
  settings.estimate_model_tilt = true;
  Vector6d s0;
  s0 << 1.0, 2.0, 0.1, 0.7, 0.05, -0.03;
  Matrix6d P0 = Matrix6d::Identity() * 1e-4;
  P0(kStatePitch, kStatePitch) = 4e-6;
  P0(kStateRoll, kStateRoll) = 1e-6;
  P0(kStatePitch, kStateRoll) = P0(kStateRoll, kStatePitch) = 1e-6;
  PoseEkf ekf(s0, P0, settings);
  EXPECT_TRUE((ekf.covariance().block<2, 2>(kStateTiltX, kStateTiltX).isZero(0.0)));
  const Eigen::Matrix2d P_e = ekf.covariance().block<2, 2>(kStatePitch, kStatePitch);
  ekf.beginTerrainModel({1.0, 2.0, 0.1});
  EXPECT_EQ(ekf.terrainAnchor(), Eigen::Vector3d(1.0, 2.0, 0.1));
  EXPECT_TRUE((ekf.covariance().block<2, 2>(kStateTiltX, kStateTiltX).isZero(0.0)));  // not yet
  ekf.predict(0.0, Eigen::Vector3d::Zero(), 0.1);
  // The tilt seen at the scan's heading is the scan pose's attitude error: G prior G^T = P_e.
  const Eigen::Matrix2d G = PoseEkf::tiltToAttitude(0.7);
  const Eigen::Matrix2d prior = ekf.covariance().block<2, 2>(kStateTiltX, kStateTiltX);
  EXPECT_LT((G * prior * G.transpose() - P_e).norm(), 1e-12 * P_e.norm());
  // Independent of the rest of the state, and the transition forgets the old tilt (the smoother's Markov chain).
  EXPECT_TRUE((ekf.covariance().block<2, 10>(kStateTiltX, 0).isZero(0.0)));
  EXPECT_TRUE(ekf.lastJacobian().middleRows<2>(kStateTiltX).isZero(0.0));
  EXPECT_EQ(ekf.state().segment<2>(kStateTiltX), Eigen::Vector2d::Zero());
  EXPECT_TRUE(isSymmetricPositiveDefinite(ekf.covariance()));
}

// A drive over rolling hills whose terrain model is tilted by t against the true terrain, with exact IMU attitude
// and rates and exact encoders: the constraints' bias is the tilt alone.
struct TiltDrive {
  double position_error_m = 0.0;
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();
  Eigen::Matrix2d tilt_covariance = Eigen::Matrix2d::Zero();
};
TiltDrive driveOverATiltedModel(bool estimate_tilt, const Eigen::Vector2d& t) {
  const Eigen::Vector3d anchor(-7.0, 0.7, rollingHills(-7.0, 0.7));
  const SurfaceTerrainModel truth = gridModel(rollingHills, 0.002);
  const SurfaceTerrainModel tilted =
      gridModel([&](double x, double y) { return rotatedHeight(rollingHills, tiltRotation(t), anchor, x, y); }, 0.002);
  EkfSettings settings;
  settings.estimate_model_tilt = estimate_tilt;
  const double dt = 0.1, speed = 0.5;  // horizontal m/s, along +x
  const auto pose = [&](int k) {
    const Eigen::Vector3d p(-7.0 + speed * dt * k, 0.7, 0.0);
    const TerrainPrediction at = *truth.predict(p, 0.0);
    return makeTransform({p.x(), p.y(), at.z_m}, at.attitude);
  };
  Matrix6d P0 = Matrix6d::Identity() * 1e-6;
  P0(kStatePitch, kStatePitch) = P0(kStateRoll, kStateRoll) = 0.003 * 0.003;  // the scan pose's attitude
  PoseEkf ekf(stateFromPose(pose(0)), P0, settings);
  ekf.beginTerrainModel(anchor);
  const int steps = 280;  // 14 m
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Isometry3d a = pose(k - 1), b = pose(k);
    const Eigen::AngleAxisd turn(a.linear().transpose() * b.linear());
    const Eigen::Vector3d w = turn.axis() * turn.angle() / dt;
    const double v = (b.translation() - a.translation()).norm() / dt;
    ekf.predict(v, w, dt);
    ekf.updateAttitude(eulerFromRotation(b.linear()));
    ekf.updateTerrain(tilted);
  }
  return {(ekf.state().head<2>() - pose(steps).translation().head<2>()).norm(), ekf.state().segment<2>(kStateTiltX),
          ekf.covariance().block<2, 2>(kStateTiltX, kStateTiltX)};
}

TEST(EkfTilt, TheFilterLearnsAModelsTiltAlongADriveAndItsPositionErrorShrinks) {
  const Eigen::Vector2d t(0.002, -0.0025);  // 0.11 and 0.14 deg: within the scan pose's 0.17 deg 1-sigma
  const TiltDrive fixed = driveOverATiltedModel(false, t);
  const TiltDrive learned = driveOverATiltedModel(true, t);
  std::cout << "position error: tilt fixed " << fixed.position_error_m << " m, learned " << learned.position_error_m
            << " m; tilt " << learned.tilt.transpose() << " (true " << t.transpose() << "), sigma "
            << learned.tilt_covariance.diagonal().cwiseSqrt().transpose() << "\n";
  EXPECT_EQ(fixed.tilt, Eigen::Vector2d::Zero());
  EXPECT_EQ(fixed.tilt_covariance, Eigen::Matrix2d::Zero());
  // Consistent: the estimate within 3 sigma of the true tilt (Mahalanobis, 2 dof, 99.9 %: 13.8), and learned:
  // its sigma well under the prior's 0.003 rad.
  const Eigen::Vector2d e = learned.tilt - t;
  EXPECT_LT(e.dot(learned.tilt_covariance.ldlt().solve(e)), 13.8);
  EXPECT_LT(std::sqrt(learned.tilt_covariance.trace()), 0.003);
  EXPECT_LT(learned.position_error_m, fixed.position_error_m);
}

TEST(EkfTilt, SwitchedOffTheTiltStatesStayExactlyZeroWithZeroVariance) {
  const AnalyticTerrain terrain;
  EkfSettings settings;
  settings.terrain_update_spacing_m = 0.0;
  Vector6d s0;
  s0 << 0.3, -0.2, 0.0, 0.4, 0.02, -0.01;
  PoseEkf ekf(s0, Matrix6d::Identity() * 1e-3, settings);
  for (int k = 0; k < 50; ++k) {
    if (k % 10 == 0) ekf.beginTerrainModel(ekf.state().head<3>());
    ekf.predict(0.4, Eigen::Vector3d(0.01, -0.02, 0.03), 0.1);
    ekf.updateAttitude({0.4, 0.02, -0.01});
    ekf.updateTerrain(terrain);
  }
  EXPECT_EQ(ekf.state().segment<2>(kStateTiltX), Eigen::Vector2d::Zero());
  EXPECT_TRUE(ekf.covariance().middleRows<2>(kStateTiltX).isZero(0.0));
  EXPECT_TRUE(isSymmetricPositiveDefinite(ekf.covariance()));
}

}  // namespace
}  // namespace tilam

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "tilam/core/rotation.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/robot_on_terrain.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/drivers/sim/world.h"

namespace tilam::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The paper scenario, simulated once for the whole suite.
class SimPaper : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Result<SimulatorConfig> config = scenarioConfig("paper-tilam", 42);
    ASSERT_TRUE(config);
    Result<Simulator> sim = Simulator::create(*config);
    ASSERT_TRUE(sim) << sim.message();
    simulator_ = std::make_unique<Simulator>(std::move(sim).value());
    Result<Session> session = simulator_->run();
    ASSERT_TRUE(session) << session.message();
    session_ = std::make_unique<Session>(std::move(session).value());
  }
  static void TearDownTestSuite() {
    session_.reset();
    simulator_.reset();
  }

  static std::unique_ptr<Simulator> simulator_;
  static std::unique_ptr<Session> session_;
};

std::unique_ptr<Simulator> SimPaper::simulator_;
std::unique_ptr<Session> SimPaper::session_;

SimulatorConfig quickConfig() {
  // The paper scenario with a coarse laser, for tests that simulate several times.
  SimulatorConfig config = scenarioConfig("paper", 7).value();
  config.laser.turntable_step_deg = 2.0;
  config.laser.beam_step_deg = 2.0;
  return config;
}

void expectIdentical(const Session& a, const Session& b) {
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    const auto& ma = a.scans[k].raw.measurements;
    const auto& mb = b.scans[k].raw.measurements;
    ASSERT_EQ(ma.size(), mb.size()) << "scan " << k;
    for (std::size_t i = 0; i < ma.size(); ++i) {
      ASSERT_EQ(ma[i].range_m, mb[i].range_m);
      ASSERT_EQ(ma[i].beam_rad, mb[i].beam_rad);
      ASSERT_EQ(ma[i].turntable_rad, mb[i].turntable_rad);
      ASSERT_EQ(ma[i].intensity, mb[i].intensity);
      ASSERT_EQ(ma[i].line, mb[i].line);
      ASSERT_EQ(a.scans[k].cloud_L.points[i], b.scans[k].cloud_L.points[i]);
      ASSERT_EQ(a.scans[k].cloud_L.label[i], b.scans[k].cloud_L.label[i]);
    }
    EXPECT_EQ(a.manifest.scans[k].t_s, b.manifest.scans[k].t_s);
    EXPECT_EQ(a.manifest.scans[k].num_points, b.manifest.scans[k].num_points);
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    ASSERT_EQ(a.imu[i].t_s, b.imu[i].t_s);
    ASSERT_EQ(a.imu[i].attitude.yaw_rad, b.imu[i].attitude.yaw_rad);
    ASSERT_EQ(a.imu[i].attitude.pitch_rad, b.imu[i].attitude.pitch_rad);
    ASSERT_EQ(a.imu[i].attitude.roll_rad, b.imu[i].attitude.roll_rad);
    ASSERT_EQ(a.imu[i].rate_B_rad_s, b.imu[i].rate_B_rad_s);
  }
  ASSERT_EQ(a.odometry.size(), b.odometry.size());
  for (std::size_t i = 0; i < a.odometry.size(); ++i) ASSERT_EQ(a.odometry[i].speed_m_s, b.odometry[i].speed_m_s);
  ASSERT_EQ(a.ground_truth.size(), b.ground_truth.size());
  for (std::size_t i = 0; i < a.ground_truth.size(); ++i)
    ASSERT_EQ(a.ground_truth[i].T_W_B.matrix(), b.ground_truth[i].T_W_B.matrix());
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (std::size_t i = 0; i < a.markers.size(); ++i) ASSERT_EQ(a.markers[i].position_W, b.markers[i].position_W);
  EXPECT_EQ(a.manifest.planned_path_W, b.manifest.planned_path_W);
}

// The independently fitted footprint plane normal (3 x 3 grid, Eigen QR), as in the robot test.
Eigen::Vector3d footprintNormal(const Terrain& terrain, const RobotGeometry& g, double x, double y, double yaw) {
  const int n = 3;
  Eigen::MatrixXd A(n * n, 3);
  Eigen::VectorXd z(n * n);
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = g.footprint_length_m * i / (n - 1), v = g.footprint_width_m * (j / (n - 1.0) - 0.5);
      const Eigen::Vector2d p = Eigen::Vector2d(x, y) + u * f + v * l;
      A.row(i * n + j) << 1.0, u, v;
      z(i * n + j) = terrain.smoothHeight(p.x(), p.y());
    }
  const Eigen::Vector3d c = A.householderQr().solve(z);
  return (Eigen::Vector3d::UnitZ() - c(1) * Eigen::Vector3d(f.x(), f.y(), 0) - c(2) * Eigen::Vector3d(l.x(), l.y(), 0))
      .normalized();
}

// ---------------------------------------------------------------------------------------------------------

TEST(SimScenario, NamesAreListedAndUnknownNamesAreErrors) {
  EXPECT_EQ(scenarioNames(), (std::vector<std::string>{"paper", "paper-tilam"}));
  for (const std::string& name : scenarioNames()) {
    const Result<SimulatorConfig> config = scenarioConfig(name, 3);
    ASSERT_TRUE(config) << name;
    EXPECT_TRUE(config->validate()) << name;
    EXPECT_EQ(config->scenario, name);
    EXPECT_EQ(config->seed, 3u);
  }
  const Result<SimulatorConfig> bad = scenarioConfig("moon", 1);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("moon"), std::string::npos);
  EXPECT_NE(bad.message().find("paper, paper-tilam"), std::string::npos);
}

TEST(SimScenario, PaperAndPaperTilamDifferOnlyInScanSpacing) {
  const SimulatorConfig paper = scenarioConfig("paper-tilam", 5).value();
  const SimulatorConfig baseline = scenarioConfig("paper", 5).value();
  EXPECT_EQ(paper.scan_spacing_m, 6.0);
  EXPECT_EQ(baseline.scan_spacing_m, 3.0);
  SimulatorConfig same = baseline;
  same.scan_spacing_m = paper.scan_spacing_m;
  same.scenario = paper.scenario;
  const Simulator a = Simulator::create(paper).value(), b = Simulator::create(same).value();
  ASSERT_EQ(a.world().trees().size(), b.world().trees().size());
  for (std::size_t i = 0; i < a.world().trees().size(); ++i)
    EXPECT_EQ(a.world().trees()[i].position_W, b.world().trees()[i].position_W);
  EXPECT_EQ(a.truePose(100.0).matrix(), b.truePose(100.0).matrix());
}

TEST(SimConfig, ValidateNamesTheBadField) {
  SimulatorConfig config;
  EXPECT_TRUE(config.validate());
  config.speed_m_s = 0.0;
  Status status = config.validate();
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("speed_m_s"), std::string::npos);
  config = SimulatorConfig();
  config.laser.range_max_m = -1.0;
  status = config.validate();
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("range_max_m"), std::string::npos);
  config = SimulatorConfig();
  config.world.num_trees = -1;
  status = config.validate();
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("num_trees"), std::string::npos);
  config = SimulatorConfig();
  config.noise_scale = 100.0;  // slip_fraction 3 > 1
  EXPECT_FALSE(config.validate());
  const Result<Session> session = simulate(config);
  ASSERT_FALSE(session);
  EXPECT_NE(session.message().find("slip_fraction"), std::string::npos);
}

// The driven path stays a regular curve: the tracking error times the plan's largest curvature (closed form
// |turn| 2 pi / length of PlannedPath) must stay under 1/2. A short, sharp arch makes that the binding limit.
TEST(SimConfig, TrackingErrorIsBoundedByThePathCurvature) {
  SimulatorConfig config;
  config.path_length_m = 1.0;
  config.path_turn_deg = 80.0;
  config.waypoint_spacing_m = 0.05;
  const double max_curvature = 80.0 * M_PI / 180.0 * 2.0 * M_PI / 1.0;
  config.path_tracking_error_m = 0.99 * 0.5 / max_curvature;
  EXPECT_TRUE(config.validate()) << config.validate().message();
  config.path_tracking_error_m = 1.01 * 0.5 / max_curvature;
  const Status status = config.validate();
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("path_tracking_error_m"), std::string::npos) << status.message();
}

TEST(SimDeterminism, SameConfigGivesIdenticalSessionsOnAnyNumberOfThreads) {
  const SimulatorConfig config = quickConfig();
  const Result<Session> a = simulate(config);
  const Result<Session> b = simulate(config);
  ASSERT_TRUE(a);
  ASSERT_TRUE(b);
  expectIdentical(*a, *b);
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    const Result<Session> single = simulate(config);
    ASSERT_TRUE(single);
    expectIdentical(*a, *single);
  }
  SimulatorConfig other = config;
  other.seed = 8;
  const Result<Session> c = simulate(other);
  ASSERT_TRUE(c);
  EXPECT_NE(a->imu[10].attitude.yaw_rad, c->imu[10].attitude.yaw_rad);
}

TEST(SimRun, ProgressIsReportedPerScanAndCancellationIsAnError) {
  const SimulatorConfig config = quickConfig();
  std::vector<std::string> steps;
  const Result<Session> session = simulate(config, [&](double fraction, std::string_view step) {
    EXPECT_GE(fraction, 0.0);
    EXPECT_LE(fraction, 1.0);
    steps.emplace_back(step);
    return true;
  });
  ASSERT_TRUE(session);
  EXPECT_NE(std::find(steps.begin(), steps.end(), "scan 1 of 6"), steps.end());
  EXPECT_NE(std::find(steps.begin(), steps.end(), "scan 6 of 6"), steps.end());
  int calls = 0;
  const Result<Session> cancelled = simulate(config, [&](double, std::string_view) { return ++calls < 3; });
  ASSERT_FALSE(cancelled);
  EXPECT_NE(cancelled.message().find("cancelled"), std::string::npos);
}

TEST(SimRun, PaperScansEveryThreeMetresIncludingTheEnd) {
  SimulatorConfig config = scenarioConfig("paper", 42).value();
  config.laser.turntable_step_deg = 2.0;
  const Simulator sim = Simulator::create(config).value();
  const std::vector<double> times = sim.scanTimes();
  ASSERT_EQ(times.size(), 6u);
  for (std::size_t k = 0; k < times.size(); ++k) EXPECT_NEAR(sim.pathDistance(times[k]), 3.0 * k, 1e-6);
  EXPECT_NEAR(sim.duration_s(), std::ceil((times.back() + sim.scanDuration_s()) * 10.0 - 1e-9) / 10.0, 1e-9);
  // The shared stops see the same poses as the paper scenario's.
  SimulatorConfig paper_config = config;
  paper_config.scan_spacing_m = 6.0;
  const Simulator paper = Simulator::create(paper_config).value();
  const std::vector<double> paper_times = paper.scanTimes();
  ASSERT_EQ(paper_times.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_LT((paper.truePose(paper_times[k]).translation() - sim.truePose(times[2 * k]).translation()).norm(), 1e-9);
}

TEST_F(SimPaper, ThreeScansAtZeroSixAndTwelveMetres) {
  const SessionManifest& m = session_->manifest;
  ASSERT_EQ(m.scans.size(), 3u);
  ASSERT_EQ(session_->scans.size(), 3u);
  EXPECT_EQ(m.scans[0].t_s, 0.0);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(m.scans[k].index, static_cast<int>(k));
    EXPECT_NEAR(simulator_->pathDistance(m.scans[k].t_s), 6.0 * k, 1e-6);
    EXPECT_NEAR(m.scans[k].duration_s, scanDuration(m.laser), 1e-12);
    EXPECT_EQ(m.scans[k].num_points, session_->scans[k].cloud_L.size());
    EXPECT_TRUE(session_->scans[k].cloud_L.validate());
  }
  // Between scans the robot drives 6 m (3D a little more) at 0.1 m/s: a bit over a minute (paper: T = 1 min).
  for (std::size_t k = 1; k < 3; ++k) {
    const double drive = m.scans[k].t_s - m.scans[k - 1].t_s - m.scans[k - 1].duration_s;
    EXPECT_GT(drive, 60.0);
    EXPECT_LT(drive, 60.0 / std::cos(15.0 * kDeg) + 1.0);
  }
  // After the last scan it drives on to the end of the path.
  EXPECT_NEAR(simulator_->pathDistance(simulator_->duration_s()), 15.0, 1e-6);
}

// The points of each scan against an independent count of the rays that meet a surface within range: every
// turntable step and beam of the fan cast from the true laser pose at the scan's start (eq. 1-3 directions),
// the true range in [range_min, range_max]. The simulator drops a return with the scenario's dropout
// probability and adds range noise, so a ray whose true range lies within 5 sigma of a limit may go either
// way: the count must lie within the dropout's binomial spread (4 sigma) of the expected one, widened by those
// rays. The ground points are compared the same way with the rays that hit the terrain.
TEST_F(SimPaper, ScanPointCountsAreTheRaysThatHitWithinRange) {
  const LaserSensor& laser = session_->manifest.laser;
  const double p = simulator_->config().laser_dropout_probability;
  const double margin = 5.0 * laser.range_noise_m;
  const int lines = turntableLineCount(laser), beams = beamCount(laser);
  for (std::size_t k = 0; k < session_->scans.size(); ++k) {
    const Eigen::Isometry3d T_W_L =
        simulator_->truePose(session_->manifest.scans[k].t_s) * session_->manifest.robot.T_B_L;
    double hits = 0.0, ground_hits = 0.0, ambiguous = 0.0;
    for (int i = 0; i < lines; ++i) {
      const double phi = (laser.turntable_min_deg + i * laser.turntable_step_deg) * kDeg;
      for (int j = 0; j < beams; ++j) {
        const double gamma = (laser.beam_min_deg + j * laser.beam_step_deg) * kDeg;
        const Eigen::Vector3d d_W = T_W_L.linear() * laserPointFromRaw(1.0, gamma, phi, laser.convention);
        const std::optional<Hit> hit =
            simulator_->world().castRay(T_W_L.translation(), d_W.normalized(), laser.range_max_m + margin);
        if (!hit) continue;
        const double r = hit->range_m;
        if (std::abs(r - laser.range_min_m) < margin || std::abs(r - laser.range_max_m) < margin) ambiguous += 1.0;
        if (r < laser.range_min_m || r > laser.range_max_m) continue;
        hits += 1.0;
        if (hit->surface == SurfaceClass::Ground) ground_hits += 1.0;
      }
    }
    const Scan& scan = session_->scans[k];
    const double n = static_cast<double>(scan.cloud_L.size());
    const double ground =
        static_cast<double>(std::count(scan.cloud_L.label.begin(), scan.cloud_L.label.end(), PointLabel::Ground));
    const auto bound = [&](double rays) { return 4.0 * std::sqrt(rays * p * (1.0 - p)) + ambiguous + 1.0; };
    EXPECT_NEAR(n, hits * (1.0 - p), bound(hits)) << "scan " << k << ": " << hits << " rays hit within range";
    EXPECT_NEAR(ground, ground_hits * (1.0 - p), bound(ground_hits)) << "scan " << k;
    // What the scan must hold for the pipeline: mostly ground, and trees for ICP to hold on to.
    EXPECT_GT(ground, n / 2) << "scan " << k;
    EXPECT_GT(n - ground, 2000.0) << "scan " << k << ": trees must give ICP something to hold on to";
  }
}

TEST_F(SimPaper, ManifestDescribesTheRun) {
  const SessionManifest& m = session_->manifest;
  EXPECT_EQ(m.source.generator, "tilam simulate");
  EXPECT_EQ(m.source.scenario, "paper-tilam");
  EXPECT_EQ(m.source.seed, 42u);
  EXPECT_FALSE(m.name.empty());
  EXPECT_TRUE(m.has_imu && m.has_odometry && m.has_ground_truth && m.has_markers);
  EXPECT_EQ(m.nominal_speed_m_s, 0.1);
  EXPECT_NEAR(m.robot.T_B_L.translation().z(), 0.5, 1e-12);
  EXPECT_TRUE(m.robot.T_B_L.linear().isIdentity(0.0));
  EXPECT_TRUE(m.robot.validate());
  EXPECT_TRUE(m.laser.validate());
  EXPECT_TRUE(m.imu.validate());
  EXPECT_TRUE(m.odometry.validate());
  EXPECT_EQ(m.imu.rate_hz, 10.0);
  // The planned path: 15 m long, inside about 15 m x 10 m, starting at the world origin.
  ASSERT_GE(m.planned_path_W.size(), 2u);
  double length = 0.0;
  Eigen::Vector2d lo = m.planned_path_W.front(), hi = lo;
  for (std::size_t i = 1; i < m.planned_path_W.size(); ++i) {
    length += (m.planned_path_W[i] - m.planned_path_W[i - 1]).norm();
    lo = lo.cwiseMin(m.planned_path_W[i]);
    hi = hi.cwiseMax(m.planned_path_W[i]);
  }
  EXPECT_NEAR(length, 15.0, 0.01);
  EXPECT_EQ(m.planned_path_W.front(), Eigen::Vector2d::Zero());
  EXPECT_LE((hi - lo).x(), 15.0);
  EXPECT_LE((hi - lo).y(), 10.0);
  EXPECT_GT((hi - lo).y(), 0.5) << "the path turns";
}

TEST(SimRun, SensorNoisesInTheManifestAreScaled) {
  SimulatorConfig config = quickConfig();
  config.noise_scale = 2.0;
  const Session session = simulate(config).value();
  EXPECT_DOUBLE_EQ(session.manifest.laser.range_noise_m, 2.0 * config.laser.range_noise_m);
  EXPECT_DOUBLE_EQ(session.manifest.imu.attitude_noise_rad, 2.0 * config.imu.attitude_noise_rad);
  EXPECT_DOUBLE_EQ(session.manifest.odometry.slip_fraction, 2.0 * config.odometry.slip_fraction);
}

TEST_F(SimPaper, GroundTruthAndImuCoverTheWholeRunAtTheImuRate) {
  const Trajectory& gt = session_->ground_truth;
  ASSERT_EQ(gt.size(), session_->imu.size());
  ASSERT_GT(gt.size(), 1500u);
  for (std::size_t k = 0; k < gt.size(); ++k) {
    EXPECT_DOUBLE_EQ(gt[k].t_s, k / 10.0);
    EXPECT_EQ(session_->imu[k].t_s, gt[k].t_s);
  }
  EXPECT_NEAR(gt.back().t_s, simulator_->duration_s(), 1e-9);
  EXPECT_EQ(gt.front().T_W_B.translation().head<2>(), Eigen::Vector2d::Zero());
  EXPECT_NEAR(gt.front().T_W_B.translation().z(), 0.0, 0.01);
  ASSERT_FALSE(session_->odometry.empty());
  EXPECT_GE(session_->odometry.back().t_s, gt.back().t_s - 0.1);
}

TEST_F(SimPaper, RobotStandsStillDuringEachScanAndEncodersReadZero) {
  const SessionManifest& m = session_->manifest;
  for (const ScanRecord& scan : m.scans) {
    const Eigen::Isometry3d at_start = simulator_->truePose(scan.t_s);
    int inside = 0;
    for (const StampedPose& pose : session_->ground_truth) {
      if (pose.t_s < scan.t_s || pose.t_s > scan.t_s + scan.duration_s) continue;
      ++inside;
      EXPECT_EQ(pose.T_W_B.matrix(), at_start.matrix()) << "t = " << pose.t_s;
    }
    EXPECT_GE(inside, 90);
    for (const OdometrySample& o : session_->odometry)
      if (o.t_s >= scan.t_s && o.t_s <= scan.t_s + scan.duration_s) {
        EXPECT_EQ(o.speed_m_s, 0.0) << "t = " << o.t_s;
      }
  }
}

TEST_F(SimPaper, EncoderSpeedsAverageToTheTrueSpeed) {
  // Distance from the encoders vs. the 3D ground-truth path length.
  const double dt = 1.0 / session_->manifest.odometry.rate_hz;
  double encoder = 0.0;
  for (const OdometrySample& o : session_->odometry) encoder += o.speed_m_s * dt;
  const double truth = pathLength(session_->ground_truth);
  // The slip is a Gauss-Markov process (sigma 3 %, tau 20 s): over ~150 s of driving its mean has a sigma of
  // about 0.03 * sqrt(2 * 20 / 150) = 1.5 %; allow 5 sigma.
  EXPECT_NEAR(encoder / truth, 1.0, 0.08);
  EXPECT_GT(truth, 15.0);
  EXPECT_LT(truth, 15.0 / std::cos(15.0 * kDeg));
}

TEST(SimRun, NoiseFreeEncodersIntegrateToTheDrivenDistanceAndCruiseAtTheNominalSpeed) {
  SimulatorConfig config = quickConfig();
  config.noise_scale = 0.0;
  const Simulator sim = Simulator::create(config).value();
  const Session session = sim.run().value();
  double encoder = 0.0, cruising = 0.0;
  std::size_t cruise_samples = 0;
  for (std::size_t i = 0; i + 1 < session.odometry.size(); ++i) {
    const OdometrySample& a = session.odometry[i];
    const OdometrySample& b = session.odometry[i + 1];
    encoder += 0.5 * (a.speed_m_s + b.speed_m_s) * (b.t_s - a.t_s);  // trapezoid rule
    EXPECT_EQ(a.speed_m_s, sim.trueSpeed(a.t_s));
    if (a.speed_m_s > 0.0999) {
      cruising += a.speed_m_s;
      ++cruise_samples;
    }
  }
  ASSERT_GT(cruise_samples, 1000u);
  EXPECT_NEAR(cruising / cruise_samples, 0.1, 1e-12);
  EXPECT_NEAR(encoder, pathLength(session.ground_truth), 0.005);
}

TEST(SimRun, NoiseFreeImuRatesIntegrateBackToTheTrueAttitude) {
  SimulatorConfig config = quickConfig();
  config.noise_scale = 0.0;
  const Session session = simulate(config).value();
  const double dt = 0.1;
  Eigen::Matrix3d R = session.ground_truth.front().T_W_B.linear();
  double max_rate = 0.0;
  for (std::size_t k = 1; k < session.imu.size(); ++k) {
    const Eigen::Vector3d w = session.imu[k].rate_B_rad_s;
    max_rate = std::max(max_rate, w.norm());
    if (w.norm() > 0.0) R = R * Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
    const EulerZYX truth = eulerFromRotation(session.ground_truth[k].T_W_B.linear());
    const EulerZYX measured = session.imu[k].attitude;
    EXPECT_NEAR(measured.yaw_rad, truth.yaw_rad, 1e-12);
    EXPECT_NEAR(measured.pitch_rad, truth.pitch_rad, 1e-12);
    EXPECT_NEAR(measured.roll_rad, truth.roll_rad, 1e-12);
  }
  EXPECT_GT(max_rate, 0.005) << "the robot turns";
  const Eigen::Matrix3d R_true = session.ground_truth.back().T_W_B.linear();
  EXPECT_LT(Eigen::AngleAxisd(R.transpose() * R_true).angle(), 1e-9);
}

TEST_F(SimPaper, NoisyImuIntegratesToTheAttitudeChangeWithinBiasAndNoise) {
  const ImuSensor& imu = session_->manifest.imu;
  const double dt = 1.0 / imu.rate_hz;
  const std::size_t window = 300;  // 30 s
  for (std::size_t start = 0; start + window < session_->imu.size(); start += window) {
    Eigen::Matrix3d R = session_->ground_truth[start].T_W_B.linear();
    for (std::size_t k = start + 1; k <= start + window; ++k) {
      const Eigen::Vector3d w = session_->imu[k].rate_B_rad_s;
      if (w.norm() > 0.0) R = R * Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
    }
    const double error =
        Eigen::AngleAxisd(R.transpose() * session_->ground_truth[start + window].T_W_B.linear()).angle();
    // Bias drift (5 sigma per axis, 3 axes) plus the random walk of the white noise.
    const double T = window * dt;
    const double bound =
        5.0 * std::sqrt(3.0) * (imu.rate_bias_rad_s * T + imu.rate_noise_rad_s * dt * std::sqrt(window));
    EXPECT_LT(error, bound) << "window starting at " << start;
  }
}

TEST_F(SimPaper, ImuAttitudeNoiseMatchesItsSigma) {
  double sum2 = 0.0;
  for (std::size_t k = 0; k < session_->imu.size(); ++k) {
    const EulerZYX truth = eulerFromRotation(session_->ground_truth[k].T_W_B.linear());
    const EulerZYX& m = session_->imu[k].attitude;
    sum2 += std::pow(wrapAngle(m.yaw_rad - truth.yaw_rad), 2) + std::pow(m.pitch_rad - truth.pitch_rad, 2) +
            std::pow(wrapAngle(m.roll_rad - truth.roll_rad), 2);
  }
  const double rms = std::sqrt(sum2 / (3.0 * session_->imu.size()));
  EXPECT_NEAR(rms, session_->manifest.imu.attitude_noise_rad, 0.1 * session_->manifest.imu.attitude_noise_rad);
}

TEST_F(SimPaper, TerrainSlopeAlongThePathIsBetweenFiveAndFifteenDegrees) {
  const Terrain& terrain = simulator_->world().terrain();
  for (const StampedPose& pose : session_->ground_truth) {
    const Eigen::Vector3d p = pose.T_W_B.translation();
    const double slope_deg = std::atan(terrain.smoothGradient(p.x(), p.y()).norm()) / kDeg;
    EXPECT_GE(slope_deg, 5.0) << "at " << p.transpose();
    EXPECT_LE(slope_deg, 15.0) << "at " << p.transpose();
  }
}

TEST_F(SimPaper, BaseStaysOnTheTerrainAndItsAttitudeIsTheFootprintSlope) {
  const World& world = simulator_->world();
  const RobotGeometry& g = session_->manifest.robot;
  // |Hessian of a Gaussian hill| <= |height| / sigma^2; a plane fitted over the footprint deviates from the
  // surface by about curvature * extent^2 (see the robot test).
  double curvature = 0.0;
  for (const GaussianHill& hill : world.terrain().hills())
    curvature += std::abs(hill.height_m) / (hill.sigma_m * hill.sigma_m);
  const double extent2 = g.footprint_length_m * g.footprint_length_m + 0.25 * g.footprint_width_m * g.footprint_width_m;
  for (const StampedPose& pose : session_->ground_truth) {
    const Eigen::Vector3d p = pose.T_W_B.translation();
    const double yaw = eulerFromRotation(pose.T_W_B.linear()).yaw_rad;
    EXPECT_NEAR(p.z(), world.terrain().smoothHeight(p.x(), p.y()), curvature * extent2 + 1e-12);
    EXPECT_LT((pose.T_W_B.linear().col(2) - footprintNormal(world.terrain(), g, p.x(), p.y(), yaw)).norm(), 1e-9);
    // Pitch and roll are the slope under the footprint: a few degrees here, never the 180 deg of a flip.
    const EulerZYX e = eulerFromRotation(pose.T_W_B.linear());
    EXPECT_LT(std::abs(e.pitch_rad), 15.0 * kDeg);
    EXPECT_LT(std::abs(e.roll_rad), 15.0 * kDeg);
  }
}

TEST(SimRun, TiltedPlaneWorldGivesTheKnownPitchAndRoll) {
  SimulatorConfig config = quickConfig();
  config.world.incline_deg = 8.0;
  config.world.incline_azimuth_deg = 90.0;  // uphill towards +y, i.e. on the left of a robot heading +x
  config.world.hill_slope_deg = 0.0;
  config.world.grass_amplitude_m = 0.0;
  config.world.num_trees = 0;
  config.path_turn_deg = 0.0;
  config.path_tracking_error_m = 0.0;
  config.noise_scale = 0.0;
  const Session across = simulate(config).value();
  for (const StampedPose& pose : across.ground_truth) {
    const EulerZYX e = eulerFromRotation(pose.T_W_B.linear());
    EXPECT_NEAR(e.yaw_rad, 0.0, 1e-12);
    EXPECT_NEAR(e.pitch_rad, 0.0, 1e-12);
    EXPECT_NEAR(e.roll_rad, 8.0 * kDeg, 1e-12);
    EXPECT_NEAR(pose.T_W_B.translation().z(), 0.0, 1e-12);
  }
  config.path_start_heading_deg = 90.0;  // straight uphill
  const Session up = simulate(config).value();
  for (const StampedPose& pose : up.ground_truth) {
    const EulerZYX e = eulerFromRotation(pose.T_W_B.linear());
    EXPECT_NEAR(e.pitch_rad, -8.0 * kDeg, 1e-12);
    EXPECT_NEAR(e.roll_rad, 0.0, 1e-12);
    EXPECT_NEAR(pose.T_W_B.translation().z(), std::tan(8.0 * kDeg) * pose.T_W_B.translation().y(), 1e-9);
  }
  // 15 m uphill on 8 deg: the path climbs 15 tan(8 deg).
  EXPECT_NEAR(up.ground_truth.back().T_W_B.translation().z(), 15.0 * std::tan(8.0 * kDeg), 1e-6);
}

TEST_F(SimPaper, TwelveMarkersSpreadAlongThePathAtTheTrueBasePositions) {
  const std::vector<Marker>& markers = session_->markers;
  ASSERT_EQ(markers.size(), 12u);
  for (std::size_t i = 0; i < markers.size(); ++i) {
    EXPECT_NEAR(simulator_->pathDistance(markers[i].t_s), 15.0 * (i + 1) / 12.0, 1e-6);
    EXPECT_LT((simulator_->truePose(markers[i].t_s).translation() - markers[i].position_W).norm(), 1e-12);
    if (i > 0) {
      EXPECT_GT(markers[i].t_s, markers[i - 1].t_s);
    }
  }
  // Consistent with the ground-truth trajectory at the nearest IMU tick (0.05 s at 0.1 m/s: 5 mm).
  for (const Marker& marker : markers) {
    const auto k = static_cast<std::size_t>(std::llround(marker.t_s * 10.0));
    ASSERT_LT(k, session_->ground_truth.size());
    EXPECT_LT((session_->ground_truth[k].T_W_B.translation() - marker.position_W).norm(), 0.0051);
  }
}

TEST_F(SimPaper, GroundLabelsAreNearTheTerrainAndOthersAreNot) {
  const World& world = simulator_->world();
  const double sigma = session_->manifest.laser.range_noise_m;
  for (std::size_t k = 0; k < session_->scans.size(); ++k) {
    const Scan& scan = session_->scans[k];
    const Eigen::Isometry3d T_W_L =
        simulator_->truePose(session_->manifest.scans[k].t_s) * session_->manifest.robot.T_B_L;
    std::size_t far_ground = 0, near_other = 0, other = 0;
    for (std::size_t i = 0; i < scan.cloud_L.size(); ++i) {
      const Eigen::Vector3d p = T_W_L * scan.cloud_L.points[i];
      const double above = p.z() - world.terrain().height(p.x(), p.y());
      if (scan.cloud_L.label[i] == PointLabel::Ground) {
        far_ground += std::abs(above) > 8.0 * sigma + 0.001;
      } else {
        ++other;
        near_other += std::abs(above) < 0.02;
      }
    }
    // A range error delta moves a point off the surface by at most delta * sqrt(1 + slope^2) (< 1.5 delta
    // with grass); 8 sigma + the quantisation is then a > 5 sigma event. Non-ground points close to the
    // ground are only the few trunk hits right above the grass.
    EXPECT_LT(far_ground, scan.cloud_L.size() / 10000 + 5) << "scan " << k;
    EXPECT_LT(near_other, other / 50 + 5) << "scan " << k;
  }
}

}  // namespace
}  // namespace tilam::sim

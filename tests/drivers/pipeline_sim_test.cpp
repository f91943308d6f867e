// The TILAM pipeline and its baselines on simulated sessions, against the simulator's ground truth.
#include "tilam/core/pipeline/pipeline.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "tilam/core/pipeline/report.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

// The paper scenario (a stop every 3 m) with a 1 deg laser, to keep the suite quick; simulated once.
class PipelineSim : public ::testing::Test {
 protected:
  static Session simulateSession(double noise_scale) {
    sim::SimulatorConfig config = sim::scenarioConfig("paper", 11).value();
    config.laser.turntable_step_deg = 1.0;
    config.laser.beam_step_deg = 1.0;
    config.noise_scale = noise_scale;
    Result<Session> session = sim::simulate(config);
    EXPECT_TRUE(session) << session.message();
    return std::move(session).value();
  }
  static void SetUpTestSuite() {
    noisy_ = std::make_unique<Session>(simulateSession(1.0));
    clean_ = std::make_unique<Session>(simulateSession(0.0));
  }
  static void TearDownTestSuite() {
    noisy_.reset();
    clean_.reset();
  }
  static PipelineResult run(const Session& session, LocalizationMethod method, bool terrain_update = true) {
    PipelineSettings settings;
    settings.method = method;
    settings.terrain_update = terrain_update;
    Result<PipelineResult> result = runPipeline(session, settings);
    EXPECT_TRUE(result) << result.message();
    return std::move(result).value();
  }
  static std::unique_ptr<Session> noisy_, clean_;
};

std::unique_ptr<Session> PipelineSim::noisy_;
std::unique_ptr<Session> PipelineSim::clean_;

std::vector<int> usedScans(const PipelineResult& r) {
  std::vector<int> used;
  for (const ScanOutcome& s : r.scans)
    if (s.used) used.push_back(s.scan_index);
  return used;
}

TEST_F(PipelineSim, TilamUsesTheScansSixMetresApartTheBaselineEveryScan) {
  ASSERT_EQ(noisy_->scans.size(), 6u);  // 0, 3, ..., 15 m
  const PipelineResult tilam = run(*noisy_, LocalizationMethod::Tilam);
  EXPECT_EQ(usedScans(tilam), (std::vector<int>{0, 2, 4}));
  const ProcessReport tilam_report = makeReport(*noisy_, tilam);
  EXPECT_EQ(tilam_report.num_icp_matches, 2u);  // the paper: two ICP matches for the 15 m path
  EXPECT_EQ(tilam.terrain_models.size(), 3u);
  const PipelineResult baseline = run(*noisy_, LocalizationMethod::IcpSlam);
  EXPECT_EQ(usedScans(baseline), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(makeReport(*noisy_, baseline).num_icp_matches, 5u);  // ... against the baseline's five
  EXPECT_TRUE(baseline.terrain_models.empty());
  const PipelineResult odometry = run(*noisy_, LocalizationMethod::Odometry);
  EXPECT_EQ(makeReport(*noisy_, odometry).num_icp_matches, 0u);
}

TEST_F(PipelineSim, AcceptedMergesLandOnTheTruePose) {
  // Oracle: the simulator's pose at each scan. ICP from the EKF's guess must land within 3 cm / 0.3 deg.
  for (LocalizationMethod method : {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam}) {
    const PipelineResult r = run(*noisy_, method);
    for (const ScanOutcome& s : r.scans) {
      if (!s.registration || !s.registration->accepted) continue;
      const Eigen::Isometry3d truth = *groundTruthScanPose(*noisy_, static_cast<std::size_t>(s.scan_index));
      const Eigen::Isometry3d error = truth.inverse() * s.T_W_B;
      EXPECT_LT(error.translation().norm(), 0.03) << toString(method) << " scan " << s.scan_index;
      EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.3) << toString(method);
    }
  }
}

TEST_F(PipelineSim, NoiseFreeSensorsGiveMillimetreTrajectories) {
  // Without sensor noise every method must follow the truth (dead reckoning is then exact up to the
  // integration of eq. 10 at 10 Hz); the terrain constraint must not pull it away.
  for (LocalizationMethod method :
       {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
    const ProcessReport report = makeReport(*clean_, run(*clean_, method));
    ASSERT_TRUE(report.markers);
    EXPECT_EQ(report.markers->num_scored, clean_->markers.size());
    EXPECT_LT(report.markers->d.max_abs_m, 0.01) << toString(method);
  }
}

TEST_F(PipelineSim, ErrorsStayWithinTheFilterCovariance) {
  // Consistency of the EKF on the noisy session: the position error exceeds 4 sigma at almost no pose.
  for (LocalizationMethod method : {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam}) {
    const PipelineResult r = run(*noisy_, method);
    std::size_t outside = 0;
    for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
      const auto truth = interpolatePose(noisy_->ground_truth, r.trajectory[k].t_s);
      ASSERT_TRUE(truth);
      const double error = (r.trajectory[k].T_W_B.translation() - truth->translation()).norm();
      if (error > 4.0 * r.position_sigma_m[k] + 0.005) ++outside;
    }
    EXPECT_LT(static_cast<double>(outside), 0.02 * static_cast<double>(r.trajectory.size())) << toString(method);
  }
}

TEST_F(PipelineSim, SmoothedRunsUseTheWholeRunAndStayConsistent) {
  for (LocalizationMethod method : {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam}) {
    PipelineSettings settings;
    settings.method = method;
    const PipelineResult filter = runPipeline(*noisy_, settings).value();
    settings.smooth = true;
    const PipelineResult smoothed = runPipeline(*noisy_, settings).value();
    ASSERT_EQ(smoothed.trajectory.size(), filter.trajectory.size());
    EXPECT_TRUE(filter.filter_trajectory.empty());
    ASSERT_EQ(smoothed.filter_trajectory.size(), filter.trajectory.size());
    // The filter's own record is kept as it was; the map and the scans are the online ones.
    for (std::size_t k = 0; k < filter.trajectory.size(); ++k)
      ASSERT_TRUE(smoothed.filter_trajectory[k].T_W_B.isApprox(filter.trajectory[k].T_W_B, 1e-12)) << k;
    EXPECT_EQ(smoothed.map_W.size(), filter.map_W.size());
    // The last pose has no future: smoothed = filtered. Elsewhere the smoothed covariance is no larger, and
    // the errors stay within it (the smoother's consistency), and the error against the truth shrinks.
    EXPECT_TRUE(smoothed.trajectory.back().T_W_B.isApprox(filter.trajectory.back().T_W_B, 1e-12));
    double filter_sq = 0.0, smoothed_sq = 0.0;
    std::size_t outside = 0;
    for (std::size_t k = 0; k < filter.trajectory.size(); ++k) {
      ASSERT_LE(smoothed.position_sigma_m[k], filter.position_sigma_m[k] * (1.0 + 1e-9) + 1e-12) << k;
      const auto truth = interpolatePose(noisy_->ground_truth, filter.trajectory[k].t_s);
      ASSERT_TRUE(truth);
      const double e_f = (filter.trajectory[k].T_W_B.translation() - truth->translation()).norm();
      const double e_s = (smoothed.trajectory[k].T_W_B.translation() - truth->translation()).norm();
      filter_sq += e_f * e_f, smoothed_sq += e_s * e_s;
      if (e_s > 4.0 * smoothed.position_sigma_m[k] + 0.005) ++outside;
    }
    EXPECT_LT(static_cast<double>(outside), 0.02 * static_cast<double>(filter.trajectory.size())) << toString(method);
    EXPECT_LT(smoothed_sq, 0.7 * filter_sq) << toString(method);
    EXPECT_EQ(runVariantName(smoothed.settings), std::string(toString(method)) + "-smooth");
  }
}

TEST_F(PipelineSim, MapHoldsTheMergedScansWithTheirGroundSplit) {
  const PipelineResult r = run(*noisy_, LocalizationMethod::Tilam);
  ASSERT_FALSE(r.map_W.empty());
  ASSERT_EQ(r.map_W.label.size(), r.map_W.size());
  ASSERT_EQ(r.map_W.line.size(), r.map_W.size());
  std::size_t ground = 0;
  for (std::size_t i = 0; i < r.map_W.size(); ++i) {
    EXPECT_TRUE(r.map_W.line[i] == 0 || r.map_W.line[i] == 2 || r.map_W.line[i] == 4);
    ground += r.map_W.label[i] == PointLabel::Ground ? 1 : 0;
  }
  EXPECT_GT(ground, r.map_W.size() / 2);  // the simulated scans are mostly terrain
  // Deduplicated: fewer points than the three scans together.
  std::size_t merged = 0;
  for (int k : {0, 2, 4}) merged += noisy_->scans[static_cast<std::size_t>(k)].cloud_L.size();
  EXPECT_LT(r.map_W.size(), merged);
}

TEST_F(PipelineSim, InitialErrorIsForgottenAndTableThreeIsMeasured) {
  PipelineSettings settings;
  const PipelineResult nominal = run(*clean_, LocalizationMethod::Tilam);
  const Eigen::Vector3d initial_error = Eigen::Vector3d::Constant(0.2);
  const double threshold_m = 0.02;
  Result<std::vector<ConvergenceRow>> rows = convergenceStudy(*clean_, settings, nominal, {initial_error}, threshold_m);
  ASSERT_TRUE(rows) << rows.message();
  ASSERT_EQ(rows->size(), 1u);
  const ConvergenceRow& row = rows->front();
  // The motion starts after the first scan's sweep (with the encoder's 10 Hz resolution).
  EXPECT_NEAR(row.start_s, clean_->manifest.scans[0].t_s + clean_->manifest.scans[0].duration_s, 0.11);
  ASSERT_GT(row.period_s, 0.0) << "a 0.35 m error cannot be within 2 cm from the start";

  // What the period means, checked on the perturbed run itself: from start + period on, every pose stays within
  // the threshold of the run without the error; the pose just before was outside it.
  settings.initial_position_error_m = initial_error;
  Result<PipelineResult> perturbed = runPipeline(*clean_, settings);
  ASSERT_TRUE(perturbed) << perturbed.message();
  const double converged_s = row.start_s + row.period_s;
  double last_outside_s = -1.0;
  std::size_t after = 0;
  for (const StampedPose& p : perturbed->trajectory) {
    if (p.t_s < row.start_s) continue;
    const std::optional<Eigen::Isometry3d> q = interpolatePose(nominal.trajectory, p.t_s);
    ASSERT_TRUE(q) << p.t_s;
    const double distance = (p.T_W_B.translation() - q->translation()).norm();
    if (p.t_s >= converged_s) {
      ++after;
      EXPECT_LE(distance, threshold_m) << "at t = " << p.t_s << " s, after the period ended at " << converged_s;
    } else if (distance > threshold_m) {
      last_outside_s = p.t_s;
    }
  }
  EXPECT_GT(after, 0u) << "the period ends after the run";
  ASSERT_GE(last_outside_s, row.start_s) << "never outside the threshold before the period ended";
  // The last pose outside is the one just before the period's end (the trajectory's 10 Hz step).
  EXPECT_LT(converged_s - last_outside_s, 0.11);
  // The error goes at the first ICP merge, at the first used scan after the start (README, Table 3).
  EXPECT_GT(row.distance_at_next_scan_m, threshold_m);
}

TEST_F(PipelineSim, MissingLogsAndBadSettingsAreErrors) {
  Session no_imu = *clean_;
  no_imu.imu.clear();
  EXPECT_FALSE(runPipeline(no_imu, PipelineSettings{}));
  PipelineSettings bad;
  bad.tilam_spacing_m = -1.0;
  const Result<PipelineResult> r = runPipeline(*clean_, bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("tilam_spacing_m"), std::string::npos);
  int calls = 0;
  const Result<PipelineResult> cancelled =
      runPipeline(*clean_, PipelineSettings{}, [&](double, std::string_view) { return ++calls < 5; });
  ASSERT_FALSE(cancelled);
  EXPECT_NE(cancelled.message().find("cancelled"), std::string::npos);
}

TEST(PipelineNames, MethodsAndTerrainModelsRoundTrip) {
  for (LocalizationMethod m : {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
    LocalizationMethod parsed{};
    ASSERT_TRUE(fromString(toString(m), parsed));
    EXPECT_EQ(parsed, m);
  }
  LocalizationMethod unused{};
  const Status bad = fromString("slam", unused);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("tilam, icp-slam, odometry"), std::string::npos);
  PipelineSettings s;
  EXPECT_EQ(runVariantName(s), "tilam");
  s.terrain_update = false;
  EXPECT_EQ(runVariantName(s), "tilam-no-terrain-update");
  s.terrain_update = true;
  s.terrain = TerrainModelKind::Paper;
  s.initial_position_error_m = Eigen::Vector3d(0.1, 0.2, 0.3);
  EXPECT_EQ(runVariantName(s), "tilam-paper-terrain-init-0.1-0.2-0.3");
}

}  // namespace
}  // namespace tilam

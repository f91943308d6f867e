// The pipeline fed one measurement at a time (OnlinePipeline), against the batch run over the same session and
// against the simulator's ground truth on a run longer than the laser's reach.
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/drivers/sim/replay.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

Session simulateSession(sim::SimulatorConfig config) {
  config.laser.turntable_step_deg = 1.0;
  config.laser.beam_step_deg = 1.0;
  Result<Session> session = sim::simulate(config);
  EXPECT_TRUE(session) << session.message();
  return std::move(session).value();
}

PipelineResult runOnline(const Session& session, const PipelineSettings& settings) {
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, settings);
  EXPECT_TRUE(pipeline) << pipeline.message();
  for (const sim::SensorEvent& e : sim::arrivalOrder(session)) {
    const Status s = sim::feed(*pipeline, session, e);
    EXPECT_TRUE(s) << s.message();
  }
  EXPECT_TRUE(pipeline->finish());
  return pipeline->result();
}

void expectSameRun(const PipelineResult& a, const PipelineResult& b) {
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    ASSERT_EQ(a.trajectory[i].t_s, b.trajectory[i].t_s);
    ASSERT_TRUE(a.trajectory[i].T_W_B.isApprox(b.trajectory[i].T_W_B, 1e-12)) << "pose " << i;
  }
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t i = 0; i < a.scans.size(); ++i) {
    EXPECT_EQ(a.scans[i].scan_index, b.scans[i].scan_index);
    EXPECT_EQ(a.scans[i].used, b.scans[i].used);
    EXPECT_EQ(a.scans[i].merged, b.scans[i].merged);
    EXPECT_EQ(a.scans[i].registration.has_value(), b.scans[i].registration.has_value());
  }
  EXPECT_EQ(a.intervals.size(), b.intervals.size());
  EXPECT_EQ(a.terrain_models.size(), b.terrain_models.size());
  ASSERT_EQ(a.map_W.size(), b.map_W.size());
  EXPECT_EQ(a.map_W.points, b.map_W.points);
  EXPECT_EQ(a.map_W.label, b.map_W.label);
  EXPECT_EQ(a.map_W.line, b.map_W.line);
}

TEST(OnlinePipeline, FedInArrivalOrderItEqualsTheBatchRun) {
  const Session session = simulateSession(sim::scenarioConfig("paper", 11).value());
  for (LocalizationMethod method :
       {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
    SCOPED_TRACE(toString(method));
    PipelineSettings settings;
    settings.method = method;
    const Result<PipelineResult> batch = runPipeline(session, settings);
    ASSERT_TRUE(batch) << batch.message();
    expectSameRun(runOnline(session, settings), *batch);
  }
}

TEST(OnlinePipeline, LatestScanAndMapFollowTheMerges) {
  const Session session = simulateSession(sim::scenarioConfig("paper", 12).value());
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, PipelineSettings{});
  ASSERT_TRUE(pipeline);
  EXPECT_FALSE(pipeline->started());
  EXPECT_TRUE(pipeline->latestScan().empty());
  std::size_t scans_seen = 0;
  for (const sim::SensorEvent& e : sim::arrivalOrder(session)) {
    const Status s = sim::feed(*pipeline, session, e);
    ASSERT_TRUE(s) << s.message();
    const std::vector<ScanOutcome>& scans = pipeline->result().scans;
    if (scans.size() == scans_seen) continue;
    scans_seen = scans.size();
    if (!scans.back().used) continue;
    // The newest scan: every point of it, at its corrected pose, with its ground split and index.
    const PointCloud& latest = pipeline->latestScan();
    const std::size_t index = static_cast<std::size_t>(scans.back().scan_index);
    ASSERT_EQ(latest.size(), session.scans[index].cloud_L.size());
    EXPECT_EQ(latest.label.size(), latest.size());
    EXPECT_TRUE(
        std::all_of(latest.line.begin(), latest.line.end(), [&](int l) { return l == scans.back().scan_index; }));
    const Eigen::Isometry3d T_W_L = scans.back().T_W_B * session.manifest.robot.T_B_L;
    EXPECT_LE((latest.points[0] - T_W_L * session.scans[index].cloud_L.points[0]).norm(), 1e-9);
    // The map holds the merged scans so far and nothing else.
    const PointCloud map = pipeline->map();
    EXPECT_EQ(pipeline->mapSize(), map.size());
    for (int line : map.line)
      ASSERT_TRUE(std::any_of(scans.begin(), scans.end(),
                              [&](const ScanOutcome& o) { return o.merged && o.scan_index == line; }));
  }
  ASSERT_TRUE(pipeline->finish());
  EXPECT_EQ(pipeline->result().map_W.points, pipeline->map().points);
  EXPECT_FALSE(pipeline->addImu(session.imu.back()));  // no input after finish
}

TEST(OnlinePipeline, BadInputIsAnErrorThatSticks) {
  const Session session = simulateSession(sim::scenarioConfig("paper", 13).value());
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, PipelineSettings{});
  ASSERT_TRUE(pipeline);
  ASSERT_TRUE(pipeline->addOdometry(session.odometry[1]));
  const Status earlier = pipeline->addOdometry(session.odometry[0]);
  ASSERT_FALSE(earlier);
  EXPECT_NE(earlier.message().find("not later than the one before"), std::string::npos) << earlier.message();
  EXPECT_FALSE(pipeline->addImu(session.imu[0]));  // the pipeline refuses further input after an error
  Result<OnlinePipeline> fresh = OnlinePipeline::create(session.manifest, PipelineSettings{});
  ImuSample nan = session.imu[0];
  nan.attitude.roll_rad = std::nan("");
  const Status not_finite = fresh->addImu(nan);
  ASSERT_FALSE(not_finite);
  EXPECT_NE(not_finite.message().find("imu"), std::string::npos) << not_finite.message();
  PipelineSettings bad;
  bad.registration_target_margin_m = -1.0;
  const Result<OnlinePipeline> invalid = OnlinePipeline::create(session.manifest, bad);
  ASSERT_FALSE(invalid);
  EXPECT_NE(invalid.message().find("registration_target_margin_m"), std::string::npos) << invalid.message();
}

// A 54 m run, beyond the laser's 30 m: the ICP target near the last scans holds only the nearby map, so its size
// stays flat while the map grows, and the poses equal those of a run whose target is the whole map.
TEST(OnlinePipeline, TheIcpTargetIsTheMapNearTheScanAndCroppingChangesNothing) {
  sim::SimulatorConfig config = sim::scenarioConfig("paper", 21).value();
  config.path_length_m = 54.0;
  config.path_turn_deg = 10.0;
  config.scan_spacing_m = 6.0;
  config.world.incline_deg = 3.0;
  config.world.num_trees = 48;
  const Session session = simulateSession(config);
  PipelineSettings cropped;
  cropped.method = LocalizationMethod::IcpSlam;
  cropped.icp_slam_spacing_m = 6.0;
  PipelineSettings whole = cropped;
  whole.registration_target_margin_m = 1e4;
  const Result<PipelineResult> a = runPipeline(session, cropped);
  const Result<PipelineResult> b = runPipeline(session, whole);
  ASSERT_TRUE(a) << a.message();
  ASSERT_TRUE(b) << b.message();

  std::vector<std::size_t> target_cropped, target_whole;
  for (std::size_t i = 0; i < a->scans.size(); ++i) {
    if (!a->scans[i].registration) continue;
    target_cropped.push_back(a->scans[i].registration->num_target_points);
    target_whole.push_back(b->scans[i].registration->num_target_points);
    EXPECT_TRUE(a->scans[i].registration->accepted) << "scan " << a->scans[i].scan_index;
    // Every source point's correspondences lie within the crop: the registrations agree.
    EXPECT_TRUE(a->scans[i].T_W_B.isApprox(b->scans[i].T_W_B, 1e-9)) << "scan " << a->scans[i].scan_index;
  }
  ASSERT_GE(target_cropped.size(), 8u);
  // The whole map keeps growing; near the end the cropped target is well below it, and no larger than its
  // size in the middle of the run (flat, not growing).
  EXPECT_GT(target_whole.back(), 2 * target_whole[2]);
  EXPECT_LT(target_cropped.back(), target_whole.back() * 3 / 4);
  EXPECT_LT(target_cropped.back(), 3 * target_cropped[target_cropped.size() / 2] / 2);
  // And the run still lands on the truth.
  EXPECT_LE((a->trajectory.back().T_W_B.translation() - session.ground_truth.back().T_W_B.translation()).norm(), 0.5);
}

// Feeds events from `next` on until the pipeline has processed `count` scans; returns the next event's position.
std::size_t feedUntilScans(OnlinePipeline& pipeline, const Session& session,
                           const std::vector<sim::SensorEvent>& events, std::size_t next, std::size_t count) {
  for (; next < events.size() && pipeline.result().scans.size() < count; ++next) {
    const Status s = sim::feed(pipeline, session, events[next]);
    EXPECT_TRUE(s) << s.message();
  }
  return next;
}

// The paper scenario stops every 3 m; TILAM's 6 m spacing skips every other stop. A request before a skipped
// scan is added makes the pipeline use it (an ICP merge like any used scan); the scans before are as in the
// batch run, which no request touches.
TEST(OnlinePipeline, ARequestedScanIsUsedWhateverTheSpacing) {
  const Session session = simulateSession(sim::scenarioConfig("paper", 14).value());
  const PipelineSettings settings;
  const Result<PipelineResult> batch = runPipeline(session, settings);
  ASSERT_TRUE(batch) << batch.message();
  const auto skipped =
      std::find_if(batch->scans.begin(), batch->scans.end(), [](const ScanOutcome& o) { return !o.used; });
  ASSERT_NE(skipped, batch->scans.end());
  EXPECT_TRUE(std::none_of(batch->scans.begin(), batch->scans.end(), [](const ScanOutcome& o) { return o.requested; }));
  const int k = skipped->scan_index;

  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, settings);
  ASSERT_TRUE(pipeline) << pipeline.message();
  for (const sim::SensorEvent& e : sim::arrivalOrder(session)) {
    const bool is_k = e.kind == sim::SensorEvent::Kind::Scan && static_cast<int>(e.index) == k;
    if (is_k) {
      pipeline->requestScan();
      pipeline->requestScan();  // two requests before one scan are one
      EXPECT_TRUE(pipeline->scanRequested());
    }
    ASSERT_TRUE(sim::feed(*pipeline, session, e));
    if (is_k) {
      EXPECT_FALSE(pipeline->scanRequested());
    }
  }
  ASSERT_TRUE(pipeline->finish());
  const PipelineResult& online = pipeline->result();
  ASSERT_EQ(online.scans.size(), batch->scans.size());
  for (std::size_t i = 0; i < online.scans.size(); ++i) {
    const ScanOutcome& o = online.scans[i];
    if (o.scan_index < k) {
      EXPECT_EQ(o.used, batch->scans[i].used) << "scan " << o.scan_index;
      EXPECT_TRUE(o.T_W_B.isApprox(batch->scans[i].T_W_B, 1e-12)) << "scan " << o.scan_index;
    } else if (o.scan_index == k) {
      EXPECT_TRUE(o.used);
      EXPECT_TRUE(o.requested);
      ASSERT_TRUE(o.registration.has_value());
      EXPECT_TRUE(o.merged) << o.registration->rejection_reason;
      EXPECT_LT(o.odometry_distance_m, (1.0 - settings.scan_spacing_tolerance) * settings.tilam_spacing_m);
    } else {
      EXPECT_FALSE(o.requested) << "scan " << o.scan_index;
    }
  }
  EXPECT_TRUE(std::any_of(online.map_W.line.begin(), online.map_W.line.end(), [&](int l) { return l == k; }));
}

// Dead reckoning from a start 0.36 m off (the first scan still defines W): a skipped scan merged on request is
// registered against the first scan, which lands it near the simulator's truth, far closer than its prior.
TEST(OnlinePipeline, MergeLatestRegistersASkippedScanNearTheTruth) {
  const Session session = simulateSession(sim::scenarioConfig("paper", 15).value());
  PipelineSettings settings;
  settings.method = LocalizationMethod::Odometry;
  settings.icp_slam_spacing_m = 6.0;  // odometry uses every other stop
  settings.initial_position_error_m = Eigen::Vector3d(0.3, -0.2, 0.0);
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, settings);
  ASSERT_TRUE(pipeline) << pipeline.message();
  const Result<MergeOutcome> too_early = pipeline->mergeLatest();
  ASSERT_FALSE(too_early);
  EXPECT_NE(too_early.message().find("no scan has been processed yet"), std::string::npos) << too_early.message();

  const std::vector<sim::SensorEvent> events = sim::arrivalOrder(session);
  std::size_t next = feedUntilScans(*pipeline, session, events, 0, 1);
  const Result<MergeOutcome> first = pipeline->mergeLatest();
  ASSERT_FALSE(first);
  EXPECT_NE(first.message().find("scan 0 is already in the map"), std::string::npos) << first.message();

  next = feedUntilScans(*pipeline, session, events, next, 2);
  ASSERT_EQ(pipeline->result().scans.size(), 2u);
  const ScanOutcome before = pipeline->result().scans[1];
  ASSERT_FALSE(before.used);
  ASSERT_FALSE(before.merged);
  const std::size_t map_before = pipeline->mapSize();
  const std::size_t poses_before = pipeline->result().trajectory.size();
  const Eigen::Isometry3d ekf_before = pipeline->result().trajectory.back().T_W_B;

  const Result<MergeOutcome> merge = pipeline->mergeLatest();
  ASSERT_TRUE(merge) << merge.message();
  EXPECT_EQ(merge->scan_index, before.scan_index);
  ASSERT_TRUE(merge->registration.accepted) << merge->registration.rejection_reason;
  const ScanOutcome& after = pipeline->result().scans[1];
  EXPECT_TRUE(after.merged);
  EXPECT_TRUE(after.merged_on_request);
  EXPECT_FALSE(after.used);
  ASSERT_TRUE(after.registration.has_value());
  EXPECT_GT(after.num_ground, 0u);
  EXPECT_EQ(after.num_ground + after.num_non_ground, after.num_points);

  // Truth at the scan's time; the prior is dead reckoning from the wrong start.
  const std::optional<Eigen::Isometry3d> truth = interpolatePose(session.ground_truth, after.t_s);
  ASSERT_TRUE(truth.has_value());
  const double prior_error = (after.T_W_B_prior.translation() - truth->translation()).norm();
  const double merged_error = (after.T_W_B.translation() - truth->translation()).norm();
  EXPECT_GT(prior_error, 0.25);
  EXPECT_LT(merged_error, 0.02);
  EXPECT_LT(merged_error, prior_error / 3.0);

  // The map grew by the voxels this scan opened (a voxel keeps the line of the scan that opened it), and the
  // newest scan is this one at its registered pose. The EKF is not corrected.
  const PointCloud map = pipeline->map();
  const auto opened = static_cast<std::size_t>(std::count(map.line.begin(), map.line.end(), after.scan_index));
  EXPECT_GT(opened, 0u);
  EXPECT_EQ(pipeline->mapSize(), map_before + opened);
  const PointCloud& latest = pipeline->latestScan();
  ASSERT_EQ(latest.size(), after.num_points);
  EXPECT_TRUE(std::all_of(latest.line.begin(), latest.line.end(), [&](int l) { return l == after.scan_index; }));
  EXPECT_EQ(pipeline->result().trajectory.size(), poses_before);
  EXPECT_EQ(pipeline->result().trajectory.back().T_W_B.matrix(), ekf_before.matrix());

  const Result<MergeOutcome> again = pipeline->mergeLatest();
  ASSERT_FALSE(again);
  EXPECT_NE(again.message().find("scan 1 is already in the map"), std::string::npos) << again.message();

  // The run goes on (`after` refers into the growing outcome list); the final map holds the merged scan.
  const int k = after.scan_index;
  for (; next < events.size(); ++next) ASSERT_TRUE(sim::feed(*pipeline, session, events[next]));
  ASSERT_TRUE(pipeline->finish());
  EXPECT_TRUE(pipeline->result().scans[1].merged_on_request);
  EXPECT_TRUE(std::any_of(pipeline->result().map_W.line.begin(), pipeline->result().map_W.line.end(),
                          [&](int l) { return l == k; }));
}

}  // namespace
}  // namespace tilam

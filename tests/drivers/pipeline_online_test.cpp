// The pipeline fed one measurement at a time (OnlinePipeline), against the batch run over the same session and
// against the simulator's ground truth on a run longer than the laser's reach.
#include <algorithm>
#include <cmath>
#include <memory>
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

// One measurement into the pipeline (ground truth and markers are not its input).
Status feed(OnlinePipeline& pipeline, const Session& session, const sim::SensorEvent& e) {
  switch (e.kind) {
    case sim::SensorEvent::Kind::Scan:
      return pipeline.addScan(session.manifest.scans[e.index], session.scans[e.index]);
    case sim::SensorEvent::Kind::Imu:
      return pipeline.addImu(session.imu[e.index]);
    case sim::SensorEvent::Kind::Odometry:
      return pipeline.addOdometry(session.odometry[e.index]);
    default:
      return Status::ok();
  }
}

PipelineResult runOnline(const Session& session, const PipelineSettings& settings) {
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, settings);
  EXPECT_TRUE(pipeline) << pipeline.message();
  for (const sim::SensorEvent& e : sim::arrivalOrder(session)) {
    const Status s = feed(*pipeline, session, e);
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
    const Status s = feed(*pipeline, session, e);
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

}  // namespace
}  // namespace tilam

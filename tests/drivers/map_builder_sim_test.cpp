// The interactive ICP merge engine on a simulated session, against the simulator's ground truth.
#include "tilam/core/pipeline/map_builder.h"

#include <cmath>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

// The paper scenario (a stop every 3 m: scans at 0, 3, ..., 15 m) with a 1 deg laser, simulated once.
class MapBuilderSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::SimulatorConfig config = sim::scenarioConfig("paper", 11).value();
    config.laser.turntable_step_deg = 1.0;
    config.laser.beam_step_deg = 1.0;
    Result<Session> session = sim::simulate(config);
    ASSERT_TRUE(session) << session.message();
    session_ = std::make_shared<const Session>(std::move(session).value());
    for (std::size_t i = 0; i < session_->scans.size(); ++i) truth_.push_back(*groundTruthScanPose(*session_, i));
  }
  static void TearDownTestSuite() {
    session_.reset();
    truth_.clear();
  }

  // 0.3 m and 2 deg off `T_W_B`.
  static Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T_W_B) {
    const Eigen::Isometry3d offset = Eigen::Translation3d(0.2, -0.2, 0.1) *
                                     Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 0.3, 1.0).normalized());
    return T_W_B * offset;
  }
  // The ground-truth poses, with scan `moved` perturbed (none for -1).
  static std::vector<Eigen::Isometry3d> poses(int moved) {
    std::vector<Eigen::Isometry3d> out = truth_;
    if (moved >= 0) out[static_cast<std::size_t>(moved)] = perturbed(out[static_cast<std::size_t>(moved)]);
    return out;
  }
  static MapBuilderSettings settings(double map_voxel_m) {
    MapBuilderSettings s;
    s.map_voxel_m = map_voxel_m;
    return s;
  }
  static MapBuilder build(std::vector<Eigen::Isometry3d> T_W_B, std::vector<int> merged, double map_voxel_m = 0.0) {
    Result<MapBuilder> builder =
        MapBuilder::create(session_, std::move(T_W_B), std::move(merged), settings(map_voxel_m));
    EXPECT_TRUE(builder) << builder.message();
    return std::move(builder).value();
  }
  static MergeProposal proposeOk(const MapBuilder& builder, int source, int target) {
    Result<MergeProposal> proposal = builder.propose(source, target);
    EXPECT_TRUE(proposal) << proposal.message();
    return std::move(proposal).value();
  }
  static std::size_t numPoints(int scan) { return session_->scans[static_cast<std::size_t>(scan)].cloud_L.size(); }
  static void expectOnTruth(const Eigen::Isometry3d& T_W_B, int scan) {
    const Eigen::Isometry3d error = truth_[static_cast<std::size_t>(scan)].inverse() * T_W_B;
    EXPECT_LT(error.translation().norm(), 0.03) << "scan " << scan;
    EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.3) << "scan " << scan;
  }

  static std::shared_ptr<const Session> session_;
  static std::vector<Eigen::Isometry3d> truth_;
};

std::shared_ptr<const Session> MapBuilderSim::session_;
std::vector<Eigen::Isometry3d> MapBuilderSim::truth_;

TEST_F(MapBuilderSim, ProposalFromAPerturbedPoseLandsOnTheTruePoseAndAcceptMergesIt) {
  ASSERT_EQ(session_->scans.size(), 6u);
  MapBuilder builder = build(poses(1), {0});
  EXPECT_EQ(builder.map().size(), numPoints(0));
  EXPECT_EQ(builder.nextUnmergedScan(), 1);

  const MergeProposal p = proposeOk(builder, 1, -1);
  EXPECT_EQ(p.state_id, builder.stateId());
  EXPECT_TRUE(p.registration.accepted) << p.registration.rejection_reason;
  EXPECT_TRUE(p.T_W_B_before.isApprox(perturbed(truth_[1]), 1e-12));
  expectOnTruth(p.T_W_B_after, 1);
  // The clouds: every point of the source at both poses with its ground split, the map as target.
  const Eigen::Isometry3d T_B_L = session_->manifest.robot.T_B_L;
  const PointCloud& cloud_L = session_->scans[1].cloud_L;
  ASSERT_EQ(p.source_after_W.size(), numPoints(1));
  ASSERT_EQ(p.source_before_W.size(), numPoints(1));
  EXPECT_EQ(p.source_after_W.label, builder.groundLabels(1));
  EXPECT_EQ(p.source_after_W.line, std::vector<std::int32_t>(numPoints(1), 1));
  for (std::size_t i = 0; i < cloud_L.size(); i += 997) {
    EXPECT_LT((p.source_after_W.points[i] - p.T_W_B_after * T_B_L * cloud_L.points[i]).norm(), 1e-9);
    EXPECT_LT((p.source_before_W.points[i] - p.T_W_B_before * T_B_L * cloud_L.points[i]).norm(), 1e-9);
  }
  EXPECT_EQ(p.target_W.size(), builder.map().size());

  const std::uint64_t before = builder.stateId();
  ASSERT_TRUE(builder.accept(p).isOk());
  EXPECT_TRUE(builder.isMerged(1));
  EXPECT_EQ(builder.mergedScans(), (std::vector<int>{0, 1}));
  EXPECT_EQ(builder.map().size(), numPoints(0) + numPoints(1));  // map_voxel_m = 0: no deduplication
  EXPECT_TRUE(builder.pose(1).isApprox(p.T_W_B_after, 1e-15));
  EXPECT_TRUE(builder.pose(0).isApprox(truth_[0], 1e-15));
  EXPECT_NE(builder.stateId(), before);
  EXPECT_EQ(builder.nextUnmergedScan(), 2);
  EXPECT_EQ(builder.undoDepth(), 1u);
  const PointCloud scan_W = builder.scanInWorld(1);
  EXPECT_EQ(scan_W.points, p.source_after_W.points);
}

TEST_F(MapBuilderSim, MapIsDeduplicatedPerClassWithLabelsAndScanLines) {
  const double voxel_m = 0.05;
  const MapBuilder builder = build(poses(-1), {0, 1, 2}, voxel_m);
  // Oracle: the occupied voxels of each class, counted by brute force over the scans at their poses.
  std::set<std::tuple<long, long, long, PointLabel>> voxels;
  for (int k : {0, 1, 2}) {
    const PointCloud scan_W = builder.scanInWorld(k);
    for (std::size_t i = 0; i < scan_W.size(); ++i) {
      const Eigen::Vector3d v = (scan_W.points[i] / voxel_m).array().floor();
      voxels.emplace(std::lround(v.x()), std::lround(v.y()), std::lround(v.z()), scan_W.label[i]);
    }
  }
  const PointCloud& map = builder.map();
  EXPECT_EQ(map.size(), voxels.size());
  EXPECT_LT(map.size(), numPoints(0) + numPoints(1) + numPoints(2));
  ASSERT_EQ(map.label.size(), map.size());
  ASSERT_EQ(map.line.size(), map.size());
  std::set<std::int32_t> lines(map.line.begin(), map.line.end());
  EXPECT_EQ(lines, (std::set<std::int32_t>{0, 1, 2}));
  std::set<PointLabel> labels(map.label.begin(), map.label.end());
  EXPECT_EQ(labels, (std::set<PointLabel>{PointLabel::Ground, PointLabel::NonGround}));
}

TEST_F(MapBuilderSim, UndoRestoresTheExactPreviousState) {
  MapBuilder builder = build(poses(1), {0}, 0.05);
  EXPECT_FALSE(builder.undo());  // nothing to undo
  const std::vector<Eigen::Isometry3d> poses_before = builder.poses();
  const PointCloud map_before = builder.map();
  const std::vector<int> merged_before = builder.mergedScans();
  const std::uint64_t id_before = builder.stateId();

  const MergeProposal p = proposeOk(builder, 1, -1);
  ASSERT_TRUE(builder.accept(p).isOk());
  ASSERT_NE(builder.map().size(), map_before.size());
  ASSERT_TRUE(builder.undo());

  EXPECT_EQ(builder.stateId(), id_before);
  EXPECT_EQ(builder.mergedScans(), merged_before);
  EXPECT_FALSE(builder.isMerged(1));
  const std::vector<Eigen::Isometry3d> poses_after = builder.poses();
  ASSERT_EQ(poses_after.size(), poses_before.size());
  for (std::size_t i = 0; i < poses_after.size(); ++i) EXPECT_EQ(poses_after[i].matrix(), poses_before[i].matrix());
  EXPECT_EQ(builder.map().points, map_before.points);
  EXPECT_EQ(builder.map().label, map_before.label);
  EXPECT_EQ(builder.map().line, map_before.line);
  EXPECT_EQ(builder.undoDepth(), 0u);
  EXPECT_FALSE(builder.undo());
  // The proposal was computed from the restored state: it can be accepted again.
  EXPECT_TRUE(builder.accept(p).isOk());
}

TEST_F(MapBuilderSim, StaleProposalIsRefusedAfterAnotherAccept) {
  MapBuilder builder = build(poses(1), {0});
  const MergeProposal first = proposeOk(builder, 1, -1);
  const MergeProposal second = proposeOk(builder, 2, -1);
  ASSERT_TRUE(builder.accept(first).isOk());
  const Status stale = builder.accept(second, /*force=*/true);
  ASSERT_FALSE(stale.isOk());
  EXPECT_NE(stale.message().find("stale"), std::string::npos) << stale.message();
  EXPECT_FALSE(builder.isMerged(2));
  // Undo and a new accept give a new state, never the one the stale proposal saw after the first accept.
  const MergeProposal third = proposeOk(builder, 2, -1);
  ASSERT_TRUE(builder.undo());
  ASSERT_TRUE(builder.accept(first).isOk());
  EXPECT_FALSE(builder.accept(third, true).isOk());
}

TEST_F(MapBuilderSim, RegistrationThatFailsTheGateIsRefusedUnlessForced) {
  MapBuilderSettings s = settings(0.0);
  s.registration.max_rms_m = 1e-6;  // no real registration is that good
  Result<MapBuilder> created = MapBuilder::create(session_, poses(1), {0}, s);
  ASSERT_TRUE(created) << created.message();
  MapBuilder builder = std::move(created).value();
  const MergeProposal p = proposeOk(builder, 1, -1);  // not an error
  EXPECT_FALSE(p.registration.accepted);
  EXPECT_FALSE(p.registration.rejection_reason.empty());
  const Status refused = builder.accept(p);
  ASSERT_FALSE(refused.isOk());
  EXPECT_NE(refused.message().find("quality gate"), std::string::npos) << refused.message();
  EXPECT_FALSE(builder.isMerged(1));
  EXPECT_EQ(builder.undoDepth(), 0u);
  ASSERT_TRUE(builder.accept(p, /*force=*/true).isOk());
  EXPECT_TRUE(builder.isMerged(1));
  EXPECT_TRUE(builder.pose(1).isApprox(p.T_W_B_after, 1e-15));
}

TEST_F(MapBuilderSim, ProposalAgainstASingleScanLandsOnTheTruePose) {
  MapBuilder builder = build(poses(2), {});
  const MergeProposal p = proposeOk(builder, 2, 1);  // scan 1 is not merged: a scan alone is a target
  EXPECT_EQ(p.target_scan, 1);
  EXPECT_TRUE(p.registration.accepted) << p.registration.rejection_reason;
  expectOnTruth(p.T_W_B_after, 2);
  ASSERT_EQ(p.target_W.size(), numPoints(1));
  EXPECT_EQ(p.target_W.line, std::vector<std::int32_t>(numPoints(1), 1));
  EXPECT_EQ(p.target_W.points, builder.scanInWorld(1).points);
  ASSERT_TRUE(builder.accept(p).isOk());
  EXPECT_EQ(builder.mergedScans(), (std::vector<int>{2}));
  EXPECT_EQ(builder.map().size(), numPoints(2));
}

TEST_F(MapBuilderSim, AcceptOnAMergedScanReplacesItInItsPlace) {
  MapBuilder builder = build(poses(1), {1, 0});
  const MergeProposal p = proposeOk(builder, 1, -1);
  EXPECT_EQ(p.target_W.size(), numPoints(0));  // the map without the source
  EXPECT_TRUE(p.registration.accepted) << p.registration.rejection_reason;
  expectOnTruth(p.T_W_B_after, 1);
  ASSERT_TRUE(builder.accept(p).isOk());
  EXPECT_EQ(builder.mergedScans(), (std::vector<int>{1, 0}));
  EXPECT_EQ(builder.map().size(), numPoints(0) + numPoints(1));
  EXPECT_TRUE(builder.pose(1).isApprox(p.T_W_B_after, 1e-15));
  // The map holds scan 1 at its new pose (first, as merged first).
  const PointCloud scan_W = builder.scanInWorld(1);
  for (std::size_t i = 0; i < scan_W.size(); i += 499) EXPECT_EQ(builder.map().points[i], scan_W.points[i]);
}

TEST_F(MapBuilderSim, BadRequestsAreErrors) {
  const MapBuilder builder = build(poses(-1), {0});
  for (auto [source, target] : std::vector<std::pair<int, int>>{{-1, -1}, {6, -1}, {0, 6}, {0, -2}, {1, 1}})
    EXPECT_FALSE(builder.propose(source, target)) << source << " -> " << target;
  const Result<MergeProposal> alone = builder.propose(0, -1);  // the map would be the source alone
  ASSERT_FALSE(alone);
  EXPECT_NE(alone.message().find("no scan other than the source"), std::string::npos) << alone.message();
  EXPECT_THROW(builder.pose(6), std::out_of_range);
  EXPECT_THROW(builder.isMerged(-1), std::out_of_range);

  std::vector<Eigen::Isometry3d> five = poses(-1);
  five.pop_back();
  const Result<MapBuilder> mismatch = MapBuilder::create(session_, five, {0}, settings(0.0));
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.message().find("5 initial poses for 6 scans"), std::string::npos) << mismatch.message();
  EXPECT_FALSE(MapBuilder::create(session_, poses(-1), {6}, settings(0.0)));
  EXPECT_FALSE(MapBuilder::create(session_, poses(-1), {0, 0}, settings(0.0)));
  std::vector<Eigen::Isometry3d> not_finite = poses(-1);
  not_finite[3].translation().x() = std::nan("");
  const Result<MapBuilder> nan_pose = MapBuilder::create(session_, not_finite, {0}, settings(0.0));
  ASSERT_FALSE(nan_pose);
  EXPECT_NE(nan_pose.message().find("scan 3"), std::string::npos) << nan_pose.message();
  EXPECT_THROW((void)MapBuilder::create(nullptr, {}, {}, settings(0.0)), std::invalid_argument);

  const Result<MapBuilder> bad_voxel = MapBuilder::create(session_, poses(-1), {0}, settings(-1.0));
  ASSERT_FALSE(bad_voxel);
  EXPECT_NE(bad_voxel.message().find("map_voxel_m"), std::string::npos) << bad_voxel.message();
  MapBuilderSettings bad_ground = settings(0.0);
  bad_ground.ground.limit_slope = -1.0;
  const Result<MapBuilder> ground = MapBuilder::create(session_, poses(-1), {0}, bad_ground);
  ASSERT_FALSE(ground);
  EXPECT_NE(ground.message().find("ground: "), std::string::npos) << ground.message();
}

TEST_F(MapBuilderSim, CancellingThroughProgressIsAnError) {
  const MapBuilder builder = build(poses(1), {0});
  const Result<MergeProposal> at_once = builder.propose(1, -1, [](double, std::string_view) { return false; });
  ASSERT_FALSE(at_once);
  EXPECT_NE(at_once.message().find("cancelled"), std::string::npos) << at_once.message();
  int calls = 0;  // cancel inside the ICP iterations
  const Result<MergeProposal> later = builder.propose(1, -1, [&](double, std::string_view) { return ++calls < 4; });
  ASSERT_FALSE(later);
  EXPECT_EQ(calls, 4);
  EXPECT_NE(later.message().find("cancelled"), std::string::npos) << later.message();

  const Result<MapBuilder> create = MapBuilder::create(
      session_, poses(-1), {0}, settings(0.0), [](double fraction, std::string_view) { return fraction < 0.5; });
  ASSERT_FALSE(create);
  EXPECT_NE(create.message().find("cancelled"), std::string::npos) << create.message();
}

TEST_F(MapBuilderSim, ACopyIsUnaffectedByAcceptOnTheOriginal) {
  MapBuilder original = build(poses(1), {0});
  MapBuilder copy = original;
  const MergeProposal p = proposeOk(copy, 1, -1);  // a worker's copy computes the proposal
  ASSERT_TRUE(original.accept(p).isOk());
  EXPECT_TRUE(original.isMerged(1));
  EXPECT_FALSE(copy.isMerged(1));
  EXPECT_EQ(copy.mergedScans(), (std::vector<int>{0}));
  EXPECT_EQ(copy.map().size(), numPoints(0));
  EXPECT_TRUE(copy.pose(1).isApprox(perturbed(truth_[1]), 1e-12));
  EXPECT_EQ(copy.undoDepth(), 0u);
  EXPECT_NE(copy.stateId(), original.stateId());
  // The copy still is in the state the proposal saw; the original's undo leaves the copy alone.
  ASSERT_TRUE(copy.accept(p).isOk());
  ASSERT_TRUE(original.undo());
  EXPECT_TRUE(copy.isMerged(1));
  EXPECT_FALSE(original.isMerged(1));
}

}  // namespace
}  // namespace tilam

// The live model against the messages it was built from: tilam-robot's topics encoded here with the foxglove
// encoders (whose round trip foxglove_tests checks), closed forms for the terrain's slopes, and the views it
// makes of a robot (docs/architecture.md §Live monitoring).

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/foxglove/messages.h"
#include "tilam/foxglove/topics.h"
#include "tilam/inspector/live_model.h"

namespace tilam::inspector {
namespace {

namespace t = foxglove::topics;

Eigen::Isometry3d at(double x, double y) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.1 * x);
  return T;
}

void apply(LiveModel& model, const char* topic, const std::string& payload) {
  Result<bool> changed = model.apply(topic, payload);
  ASSERT_TRUE(changed) << changed.message();
  ASSERT_TRUE(*changed) << topic;
}

PointCloud labelledCloud(int n, int scan) {
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    c.points.emplace_back(1000.0 + 0.25 * i, -20.0 + 0.5 * (i % 7), 0.125 * (i % 3));
    c.label.push_back(i % 4 == 0 ? PointLabel::NonGround : PointLabel::Ground);
    c.line.push_back(scan);
  }
  return c;
}

const CloudLayer* cloudLayer(const Scene& scene, const std::string& name) {
  for (const CloudLayer& l : scene.clouds)
    if (l.name == name) return &l;
  return nullptr;
}

bool notesMention(const Scene& scene, const std::string& text) {
  for (const std::string& n : scene.notes)
    if (n.find(text) != std::string::npos) return true;
  return false;
}

TEST(LiveModel, PathIsTheTrajectoryThenThePosesReceivedAfterIt) {
  LiveModel model;
  for (int i = 0; i < 10; ++i) apply(model, t::kPose, foxglove::encodePoseInFrame(i, "world", at(0.1 * i, 0)));
  EXPECT_EQ(model.snapshot().path_W.size(), 10u);  // 10 cm apart: each one kept
  // The robot's trajectory (1 Hz) replaces the poses stamped up to its own stamp ...
  std::vector<Eigen::Isometry3d> trajectory;
  for (int i = 0; i < 20; ++i) trajectory.push_back(at(0.06 * i, 1.0));
  apply(model, t::kTrajectory, foxglove::encodePosesInFrame(9, "world", trajectory));
  ASSERT_EQ(model.snapshot().path_W.size(), 20u);
  EXPECT_TRUE(model.snapshot().path_W.back().isApprox(trajectory.back().translation()));
  ASSERT_TRUE(model.snapshot().trajectory);
  ASSERT_EQ(model.snapshot().trajectory->size(), trajectory.size());
  EXPECT_TRUE(model.snapshot().trajectory->back().T_W_B.isApprox(trajectory.back(), 1e-12));
  // ... and the poses stamped after it extend it, closer ones than 5 cm left out.
  apply(model, t::kPose, foxglove::encodePoseInFrame(10, "world", at(1.2, 1.0)));
  apply(model, t::kPose, foxglove::encodePoseInFrame(11, "world", at(1.21, 1.0)));
  apply(model, t::kPose, foxglove::encodePoseInFrame(12, "world", at(1.4, 1.0)));
  ASSERT_EQ(model.snapshot().path_W.size(), 22u);
  EXPECT_NEAR(model.snapshot().path_W.back().x(), 1.4, 1e-12);
  EXPECT_TRUE(model.snapshot().pose->isApprox(at(1.4, 1.0)));
  // The next trajectory covers those poses: they are not repeated.
  trajectory.push_back(at(1.2, 1.0));
  trajectory.push_back(at(1.4, 1.0));
  apply(model, t::kTrajectory, foxglove::encodePosesInFrame(12, "world", trajectory));
  EXPECT_EQ(model.snapshot().path_W.size(), 22u);
}

TEST(LiveModel, MapAndScanAreTheStreamedCloudsWithTheirClasses) {
  LiveModel model;
  const PointCloud map = labelledCloud(500, 3), scan = labelledCloud(40, 7);
  apply(model, t::kMap, foxglove::encodePointCloud(0, "world", map));
  apply(model, t::kScan, foxglove::encodePointCloud(0, "world", scan));
  const LiveSnapshot& s = model.snapshot();
  ASSERT_TRUE(s.map_W && s.scan_W);
  ASSERT_EQ(s.map_W->size(), map.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    EXPECT_LT((s.map_W->points[i] - map.points[i]).norm(), 1e-4) << i;  // float32 relative to a whole-metre origin
    EXPECT_EQ(s.map_W->label[i], map.label[i]);
  }
  EXPECT_EQ(s.scan_index, 7);
  EXPECT_EQ(s.scan_W->size(), scan.size());
}

TEST(LiveModel, TerrainSlopesComeFromTheStreamedMesh) {
  // A 9-degree plane: the colours carry no slope; the model recomputes it from the geometry.
  const double g = std::tan(9.0 * M_PI / 180.0);
  std::vector<Eigen::Vector3d> vertices;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) vertices.emplace_back(i, j, g * i);
  std::vector<std::array<std::uint32_t, 3>> triangles;
  for (std::uint32_t j = 0; j < 2; ++j)
    for (std::uint32_t i = 0; i < 2; ++i) {
      const std::uint32_t a = 3 * j + i;
      triangles.push_back({a, a + 1, a + 4});
      triangles.push_back({a, a + 4, a + 3});
    }
  LiveModel model;
  apply(model, t::kTerrain, foxglove::encodeTerrainSceneUpdate(0, "world", "terrain", vertices, triangles, {}));
  const LiveSnapshot& s = model.snapshot();
  ASSERT_TRUE(s.terrain_W);
  EXPECT_EQ(s.terrain_W->triangles.size(), 8u);
  for (double slope : s.terrain_W->slope_deg) EXPECT_NEAR(slope, 9.0, 1e-4);  // float vertices on the wire
  Result<std::vector<Scene>> scenes = buildLiveView(s, ViewKind::Terrain);
  ASSERT_TRUE(scenes) << scenes.message();
  ASSERT_EQ(scenes->front().surfaces.size(), 1u);
  EXPECT_EQ(scenes->front().surfaces.front().values.size(), vertices.size());
}

TEST(LiveModel, StatusFieldsAreRead) {
  LiveModel model;
  apply(model, t::kStatus,
        R"({"state":"finished","message":"","t_s":242.5,"scans_processed":40,"scans_used":20,"scans_merged":19,)"
        R"("map_points":50536,"record_dir":"/data/run1","last_registration":{"scan":38,"accepted":true,)"
        R"("rms_m":0.0123,"inlier_ratio":0.91}})");
  const RobotStatus& st = model.snapshot().status;
  EXPECT_EQ(st.state, "finished");
  EXPECT_TRUE(st.ended());
  EXPECT_DOUBLE_EQ(st.t_s, 242.5);
  EXPECT_EQ(st.scans_used, 20u);
  EXPECT_EQ(st.scans_merged, 19u);
  EXPECT_EQ(st.map_points, 50536u);
  EXPECT_EQ(st.record_dir, "/data/run1");
  EXPECT_EQ(st.last_registration, "ICP of scan 38: accepted, rms 0.012 m, inliers 91 %");
}

// The robot leaves out what it does not know (never null): no recording, no registration yet, a registration
// without inliers (no rms_m).
TEST(LiveModel, StatusWithoutItsOptionalFieldsIsRead) {
  LiveModel model;
  apply(model, t::kStatus,
        R"({"state":"running","message":"","t_s":1.5,"scans_processed":0,"scans_used":0,"scans_merged":0,)"
        R"("map_points":0,"clients":[],"scan_requests":0,"merge_requests":0,"scan_requested":false,)"
        R"("scans_requested":[],"scans_merged_on_request":[]})");
  const RobotStatus& st = model.snapshot().status;
  EXPECT_EQ(st.state, "running");
  EXPECT_FALSE(st.ended());
  EXPECT_DOUBLE_EQ(st.t_s, 1.5);
  EXPECT_EQ(st.record_dir, "");
  EXPECT_EQ(st.last_registration, "");
  apply(model, t::kStatus,
        R"({"state":"running","message":"","t_s":9.0,"scans_processed":2,"scans_used":2,"scans_merged":1,)"
        R"("map_points":100,"last_registration":{"scan":1,"accepted":false,"converged":false,"inlier_ratio":0},)"
        R"("newest_scan":{"scan":1,"used":true,"merged":false}})");
  EXPECT_EQ(model.snapshot().status.last_registration, "ICP of scan 1: rejected, inliers 0 %");
}

TEST(LiveModel, BadMessagesAreErrorsNamingTheTopicAndChangeNothing) {
  LiveModel model;
  apply(model, t::kMap, foxglove::encodePointCloud(0, "world", labelledCloud(10, 0)));
  const std::uint64_t revision = model.snapshot().revision;
  for (const char* topic : {t::kMap, t::kScan, t::kPose, t::kTrajectory, t::kTerrain, t::kStatus}) {
    Result<bool> r = model.apply(topic, std::string("\x0a\xff\xff\xff", 4));
    ASSERT_FALSE(r) << topic;
    EXPECT_EQ(r.message().rfind(std::string(topic) + ": ", 0), 0u) << r.message();
  }
  EXPECT_FALSE(model.apply(t::kStatus, "[1, 2]"));
  EXPECT_EQ(model.snapshot().revision, revision);
  EXPECT_EQ(model.snapshot().map_W->size(), 10u);
  Result<bool> other = model.apply("/some/other", "anything");
  ASSERT_TRUE(other);
  EXPECT_FALSE(*other);
  EXPECT_EQ(model.snapshot().revision, revision);
}

TEST(LiveModel, ViewsShowWhatArrivedAndSayWhatTheyWaitFor) {
  LiveModel model;
  model.setRobotName("sim robot");
  for (ViewKind v : {ViewKind::Map, ViewKind::Scan, ViewKind::Ground, ViewKind::Terrain, ViewKind::Trajectory}) {
    Result<std::vector<Scene>> scenes = buildLiveView(model.snapshot(), v);
    ASSERT_TRUE(scenes) << toString(v) << ": " << scenes.message();
    EXPECT_TRUE(scenes->front().empty()) << toString(v);
    EXPECT_TRUE(notesMention(scenes->front(), "waiting")) << toString(v);
  }
  EXPECT_FALSE(buildLiveView(model.snapshot(), ViewKind::Merge));

  const PointCloud map = labelledCloud(800, 2);
  apply(model, t::kMap, foxglove::encodePointCloud(0, "world", map));
  apply(model, t::kScan, foxglove::encodePointCloud(0, "world", labelledCloud(60, 4)));
  for (int i = 0; i < 30; ++i) apply(model, t::kPose, foxglove::encodePoseInFrame(0, "world", at(0.2 * i, 0)));
  Result<std::vector<Scene>> map_view = buildLiveView(model.snapshot(), ViewKind::Map);
  ASSERT_TRUE(map_view);
  const Scene& m = map_view->front();
  ASSERT_NE(cloudLayer(m, "map"), nullptr);
  EXPECT_EQ(cloudLayer(m, "map")->cloud.size(), map.size());
  EXPECT_EQ(cloudLayer(m, "map")->color_mode, ColorMode::Class);
  ASSERT_EQ(m.polylines.size(), 1u);
  EXPECT_EQ(m.polylines.front().points.size(), 30u);
  ASSERT_EQ(m.markers.size(), 1u);
  EXPECT_TRUE(m.markers.front().points.front().isApprox(at(5.8, 0).translation()));
  EXPECT_NE(m.title.find("sim robot"), std::string::npos);
  EXPECT_NE(m.title.find("800 points"), std::string::npos);

  Result<std::vector<Scene>> ground = buildLiveView(model.snapshot(), ViewKind::Ground);
  ASSERT_TRUE(ground);
  ASSERT_NE(cloudLayer(ground->front(), "scan"), nullptr);
  EXPECT_EQ(cloudLayer(ground->front(), "scan")->cloud.size(), 60u);
  EXPECT_NE(ground->front().title.find("scan 4"), std::string::npos);

  Result<std::vector<Scene>> top = buildLiveView(model.snapshot(), ViewKind::Trajectory);
  ASSERT_TRUE(top);
  ASSERT_NE(cloudLayer(top->front(), "map non-ground"), nullptr);
  EXPECT_EQ(cloudLayer(top->front(), "map non-ground")->cloud.size(), 200u);  // every fourth point
  EXPECT_EQ(top->front().camera, CameraPreset::Top);

  model.clear();
  EXPECT_FALSE(model.snapshot().map_W);
  EXPECT_TRUE(model.snapshot().path_W.empty());
}

}  // namespace
}  // namespace tilam::inspector

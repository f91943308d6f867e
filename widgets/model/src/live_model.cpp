#include "tilam/inspector/live_model.h"

#include <algorithm>
#include <utility>

#include <nlohmann/json.hpp>

#include "scene_parts.h"
#include "tilam/core/format.h"
#include "tilam/foxglove/messages.h"
#include "tilam/foxglove/topics.h"
#include "tilam/io/terrain_store.h"

namespace tilam::inspector {
using namespace parts;

namespace {

constexpr double kPathStepM = 0.05;  // as the path of a recorded run (pathPoints)

RobotStatus parseStatus(std::string_view payload) {
  const nlohmann::json j = nlohmann::json::parse(payload);  // throws on bad JSON: apply() reports it
  if (!j.is_object()) throw nlohmann::json::type_error::create(302, "the status is not a JSON object", &j);
  RobotStatus s;
  const auto text = [&](const char* key) {
    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
  };
  const auto count = [&](const char* key) {
    return j.contains(key) && j[key].is_number_unsigned() ? j[key].get<std::size_t>() : std::size_t{0};
  };
  s.state = text("state");
  s.message = text("message");
  s.record_dir = text("record_dir");
  if (j.contains("t_s") && j["t_s"].is_number()) s.t_s = j["t_s"].get<double>();
  s.scans_processed = count("scans_processed");
  s.scans_used = count("scans_used");
  s.scans_merged = count("scans_merged");
  s.map_points = count("map_points");
  // The robot leaves out what it does not know (record_dir, last_registration and its numbers, newest_scan): an
  // absent field is empty here, never an error.
  if (j.contains("last_registration") && j["last_registration"].is_object()) {
    const nlohmann::json& r = j["last_registration"];
    const auto has = [&](const char* key) { return r.contains(key) && r[key].is_number(); };
    s.last_registration = "ICP of scan " + std::to_string(r.value("scan", -1)) + ": " +
                          (r.value("accepted", false) ? "accepted" : "rejected");
    if (has("rms_m")) s.last_registration += ", rms " + formatFixed(r["rms_m"].get<double>(), 3) + " m";
    if (has("inlier_ratio"))
      s.last_registration += ", inliers " + formatFixed(100.0 * r["inlier_ratio"].get<double>(), 0) + " %";
  }
  return s;
}

// The index of a scan from its points' `scan` field (all the same for one scan); -1 when absent.
int scanIndexOf(const PointCloud& scan) { return scan.hasLine() && !scan.empty() ? scan.line.front() : -1; }

}  // namespace

Result<bool> LiveModel::apply(std::string_view topic, std::string_view payload) {
  namespace t = foxglove::topics;
  LiveSnapshot& s = snapshot_;
  if (topic == t::kPose) {
    Result<foxglove::PoseInFrame> pose = foxglove::decodePoseInFrame(payload);
    if (!pose) return pose.error().withContext(std::string(topic));
    s.pose = pose->T_frame_pose;
    const Eigen::Vector3d x = s.pose->translation();
    if (s.path_W.empty() || (x - s.path_W.back()).norm() >= kPathStepM) {
      s.path_W.push_back(x);
      tail_.push_back({pose->timestamp_ns, x});
    }
  } else if (topic == t::kTrajectory) {
    Result<foxglove::PosesInFrame> poses = foxglove::decodePosesInFrame(payload);
    if (!poses) return poses.error().withContext(std::string(topic));
    // The robot's trajectory replaces the path; the poses stamped after it extend it.
    std::vector<Eigen::Vector3d> path;
    const std::size_t n = poses->T_frame_poses.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = poses->T_frame_poses[i].translation();
      if (path.empty() || (x - path.back()).norm() >= kPathStepM || i + 1 == n) path.push_back(x);
    }
    tail_.erase(std::remove_if(tail_.begin(), tail_.end(),
                               [&](const TailPose& p) { return p.stamp_ns <= poses->timestamp_ns; }),
                tail_.end());
    for (const TailPose& p : tail_)
      if (path.empty() || (p.x_W - path.back()).norm() >= kPathStepM) path.push_back(p.x_W);
    s.path_W = std::move(path);
    auto trajectory = std::make_shared<Trajectory>();
    trajectory->reserve(n);
    for (std::size_t i = 0; i < n; ++i) trajectory->push_back({static_cast<double>(i), poses->T_frame_poses[i]});
    s.trajectory = std::move(trajectory);
  } else if (topic == t::kScan || topic == t::kMap) {
    Result<foxglove::StampedPointCloud> cloud = foxglove::decodePointCloud(payload);
    if (!cloud) return cloud.error().withContext(std::string(topic));
    auto shared = std::make_shared<const PointCloud>(std::move(cloud->cloud));
    if (topic == t::kScan) {
      s.scan_index = scanIndexOf(*shared);
      s.scan_W = std::move(shared);
    } else {
      s.map_W = std::move(shared);
    }
  } else if (topic == t::kTerrain) {
    Result<foxglove::SceneUpdate> update = foxglove::decodeSceneUpdate(payload);
    if (!update) return update.error().withContext(std::string(topic));
    if (update->delete_all) s.terrain_W.reset();
    if (update->entities.empty()) {
      if (!update->delete_all) return false;
    } else {
      const foxglove::SceneEntityTriangles& e = update->entities.back();
      TerrainMesh mesh;
      mesh.vertices_W = e.vertices;
      mesh.triangles.reserve(e.triangles.size());
      for (const auto& tri : e.triangles)
        mesh.triangles.push_back({static_cast<int>(tri[0]), static_cast<int>(tri[1]), static_cast<int>(tri[2])});
      mesh.slope_deg = meshVertexSlopesDeg(mesh.vertices_W, mesh.triangles);  // indices checked by the decoder
      s.terrain_W = std::make_shared<const TerrainMesh>(std::move(mesh));
    }
  } else if (topic == t::kStatus) {
    try {
      s.status = parseStatus(payload);
    } catch (const nlohmann::json::exception& e) {
      return Error(std::string(topic) + ": not a status JSON object (" + e.what() + ")");
    }
  } else {
    return false;
  }
  ++s.revision;
  return true;
}

void LiveModel::setRobotName(std::string name) {
  snapshot_.robot = std::move(name);
  ++snapshot_.revision;
}

void LiveModel::clear() {
  const std::uint64_t revision = snapshot_.revision;
  snapshot_ = LiveSnapshot{};
  snapshot_.revision = revision + 1;
  tail_.clear();
}

namespace {

std::string robotName(const LiveSnapshot& s) { return s.robot.empty() ? std::string("the robot") : s.robot; }

// The caption line on the run: its state, time and counts.
std::string statusNote(const RobotStatus& st) {
  if (st.state.empty()) return "waiting for the robot's status";
  std::string note = st.state + " at t = " + formatFixed(st.t_s, 1) + " s: " + std::to_string(st.scans_used) +
                     " scans used, " + std::to_string(st.scans_merged) + " merged";
  if (!st.message.empty()) note += " (" + st.message + ")";
  return note;
}

PolylineLayer pathLayer(const LiveSnapshot& s) {
  PolylineLayer line;
  line.name = "trajectory";
  line.legend = "EKF trajectory";
  line.points = s.path_W;
  line.color = palette::kTilam;
  return line;
}

// The robot: a cross at its base (and at the laser height it is seen at anyway).
MarkerLayer robotLayer(const LiveSnapshot& s) {
  MarkerLayer robot;
  robot.name = "robot";
  robot.legend = "robot";
  robot.points.push_back(s.pose->translation());
  robot.color = palette::kMarker;
  robot.size_m = 0.6;
  return robot;
}

void addPathAndRobot(const LiveSnapshot& s, Scene& scene) {
  if (s.path_W.size() >= 2) {
    scene.polylines.push_back(pathLayer(s));
    scene.path = s.path_W;
  }
  if (s.pose) scene.markers.push_back(robotLayer(s));
}

Scene liveMapScene(const LiveSnapshot& s, ColorMode mode) {
  Scene scene;
  const std::size_t points = s.map_W ? s.map_W->size() : 0;
  scene.title = "Live map of " + robotName(s) + ": " + thousands(points) + " points from " +
                std::to_string(s.status.scans_merged) + " scans";
  scene.notes.push_back(statusNote(s.status));
  if (!s.status.last_registration.empty()) scene.notes.push_back(s.status.last_registration);
  if (s.map_W && !s.map_W->empty()) {
    CloudLayer map;
    map.name = "map";
    map.legend = "map";
    map.cloud = *s.map_W;
    map.color_mode = mode;
    scene.clouds.push_back(std::move(map));
  } else {
    scene.notes.push_back("waiting for the first scan to start the map");
  }
  addPathAndRobot(s, scene);
  return scene;
}

Scene newestScanScene(const LiveSnapshot& s, ColorMode mode) {
  if (!s.scan_W || s.scan_W->empty()) {
    Scene scene;
    scene.title = "Newest scan of " + robotName(s);
    scene.notes.push_back("waiting for the robot's first scan");
    addPathAndRobot(s, scene);
    return scene;
  }
  Scene scene = scanScene(*s.scan_W, s.scan_index, mode);
  scene.title = "Newest scan of " + robotName(s) + " (scan " + std::to_string(s.scan_index) +
                "): " + thousands(s.scan_W->size()) + " points";
  return scene;
}

Scene liveTerrainScene(const LiveSnapshot& s) {
  Scene scene;
  scene.title = "Newest terrain model of " + robotName(s);
  if (s.terrain_W && !s.terrain_W->triangles.empty()) {
    SurfaceLayer surface = surfaceOf(*s.terrain_W);
    surface.name = "terrain";
    surface.legend = "terrain model";
    surface.value_title = "slope (deg)";
    surface.value_max = kSlopeColorScaleMaxDeg;  // as for files and the robot's colours
    const double steepest = *std::max_element(surface.values.begin(), surface.values.end());
    scene.notes.push_back(thousands(surface.triangles.size()) + " triangles, steepest " + formatFixed(steepest, 1) +
                          " deg (from the streamed mesh)");
    scene.surfaces.push_back(std::move(surface));
  } else {
    scene.notes.push_back("waiting for the robot's first terrain model");
  }
  addPathAndRobot(s, scene);
  if (!scene.polylines.empty()) {
    for (Eigen::Vector3d& p : scene.polylines.back().points) p.z() += 0.05;  // above the surface it lies on
    scene.path = scene.polylines.back().points;
  }
  return scene;
}

Scene liveTrajectoryScene(const LiveSnapshot& s) {
  Scene scene;
  scene.title = "Trajectory of " + robotName(s);
  scene.notes.push_back(statusNote(s.status));
  scene.camera = CameraPreset::Top;
  scene.frame_path_only = true;
  addPathAndRobot(s, scene);
  if (s.map_W && s.map_W->hasLabel()) {
    CloudLayer trees;
    trees.name = "map non-ground";
    trees.legend = "map: non-ground points";
    trees.cloud = withLabel(*s.map_W, PointLabel::NonGround);
    trees.color_mode = ColorMode::Fixed;
    trees.color = Rgb{150, 75, 70};
    trees.point_size_px = 1.0f;
    scene.clouds.push_back(std::move(trees));
  }
  return scene;
}

}  // namespace

Result<std::vector<Scene>> buildLiveView(const LiveSnapshot& snapshot, ViewKind view, std::optional<ColorMode> mode) {
  switch (view) {
    case ViewKind::Map:
      return single(liveMapScene(snapshot, mode.value_or(ColorMode::Class)));
    case ViewKind::Scan:
      return single(newestScanScene(snapshot, mode.value_or(ColorMode::Height)));
    case ViewKind::Ground:
      return single(newestScanScene(snapshot, mode.value_or(ColorMode::Class)));
    case ViewKind::Terrain:
      return single(liveTerrainScene(snapshot));
    case ViewKind::Trajectory:
      return single(liveTrajectoryScene(snapshot));
    case ViewKind::Merge:
      break;
  }
  return Error("the merge view is not live: the robot merges its scans itself (Robot ▸ Merge now asks it to)");
}

}  // namespace tilam::inspector

#include "robot/live_publisher.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "tilam/core/terrain/terrain_mesh.h"
#include "tilam/foxglove/messages.h"
#include "tilam/foxglove/schemas.h"
#include "tilam/foxglove/topics.h"
#include "tilam/inspector/scene.h"
#include "tilam/io/terrain_store.h"

namespace tilam::robot {
namespace {

using foxglove::topics::kBaseFrame;
using foxglove::topics::kLaserFrame;
using foxglove::topics::kWorldFrame;
namespace topics = foxglove::topics;

live::ChannelSpec protobufChannel(const std::string& topic, const std::string& schema_name) {
  Result<std::string> schema = foxglove::fileDescriptorSet(schema_name);
  if (!schema) throw std::logic_error(schema.message());
  return live::ChannelSpec{topic, "protobuf", schema_name, "protobuf", std::move(schema).value()};
}

live::ChannelSpec jsonChannel(const std::string& topic, const std::string& schema_name, const nlohmann::json& schema) {
  return live::ChannelSpec{topic, "json", schema_name, "jsonschema", schema.dump()};
}

nlohmann::json numberProperties(std::initializer_list<const char*> names) {
  nlohmann::json properties = nlohmann::json::object();
  for (const char* n : names) properties[n] = {{"type", "number"}};
  return properties;
}

// The inspector's slope colours: its ramp over 0..kSlopeColorScaleMaxDeg, a little transparent.
Eigen::Vector4f slopeColor(double slope_deg) {
  const inspector::Rgb c = inspector::palette::ramp(slope_deg / kSlopeColorScaleMaxDeg);
  return Eigen::Vector4f(c.r / 255.0f, c.g / 255.0f, c.b / 255.0f, 0.85f);
}

}  // namespace

std::uint64_t wallTimeNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

LivePublisher::LivePublisher(live::LiveServer& server, const SessionManifest& manifest, std::string record_dir)
    : server_(server), T_B_L_(manifest.robot.T_B_L), record_dir_(std::move(record_dir)) {
  const live::ChannelOptions latched{true, 1};
  pose_ = server_.addChannel(protobufChannel(topics::kPose, "foxglove.PoseInFrame"), latched);
  trajectory_ = server_.addChannel(protobufChannel(topics::kTrajectory, "foxglove.PosesInFrame"), latched);
  tf_ = server_.addChannel(protobufChannel(topics::kTf, "foxglove.FrameTransform"), live::ChannelOptions{false, 4});
  scan_ = server_.addChannel(protobufChannel(topics::kScan, "foxglove.PointCloud"), latched);
  map_ = server_.addChannel(protobufChannel(topics::kMap, "foxglove.PointCloud"), latched);
  terrain_ = server_.addChannel(protobufChannel(topics::kTerrain, "foxglove.SceneUpdate"), latched);
  imu_ = server_.addChannel(jsonChannel(topics::kImu, "tilam.Imu",
                                        {{"type", "object"},
                                         {"properties", numberProperties({"t_s", "roll_rad", "pitch_rad", "yaw_rad",
                                                                          "wx_rad_s", "wy_rad_s", "wz_rad_s"})}}),
                            live::ChannelOptions{false, 8});
  status_ = server_.addChannel(jsonChannel(topics::kStatus, "tilam.Status",
                                           {{"type", "object"},
                                            {"properties",
                                             {{"state", {{"type", "string"}}},
                                              {"message", {{"type", "string"}}},
                                              {"t_s", {{"type", "number"}}},
                                              {"scans_processed", {{"type", "integer"}}},
                                              {"scans_used", {{"type", "integer"}}},
                                              {"scans_merged", {{"type", "integer"}}},
                                              {"map_points", {{"type", "integer"}}},
                                              {"last_registration", {{"type", "object"}}},
                                              {"clients", {{"type", "array"}}},
                                              {"refused_connections", {{"type", "integer"}}},
                                              {"protocol_errors", {{"type", "integer"}}},
                                              {"record_dir", {{"type", {"string", "null"}}}},
                                              {"scan_requests", {{"type", "integer"}}},
                                              {"merge_requests", {{"type", "integer"}}},
                                              {"scan_requested", {{"type", "boolean"}}},
                                              {"scans_requested", {{"type", "array"}}},
                                              {"scans_merged_on_request", {{"type", "array"}}},
                                              {"newest_scan", {{"type", {"object", "null"}}}}}}}),
                               latched);
}

void LivePublisher::publishImu(const ImuSample& s) {
  const nlohmann::json j = {{"t_s", s.t_s},
                            {"roll_rad", s.attitude.roll_rad},
                            {"pitch_rad", s.attitude.pitch_rad},
                            {"yaw_rad", s.attitude.yaw_rad},
                            {"wx_rad_s", s.rate_B_rad_s.x()},
                            {"wy_rad_s", s.rate_B_rad_s.y()},
                            {"wz_rad_s", s.rate_B_rad_s.z()}};
  server_.publish(imu_, wallTimeNs(), j.dump());
}

void LivePublisher::publishPipeline(const OnlinePipeline& pipeline, bool final) {
  const PipelineResult& r = pipeline.result();
  const std::uint64_t now = wallTimeNs();
  if (!r.trajectory.empty() && (r.trajectory.size() > poses_sent_ || final)) {
    if (poses_sent_ == 0)
      server_.publish(tf_, now, foxglove::encodeFrameTransform(now, kBaseFrame, kLaserFrame, T_B_L_));
    // The newest pose only: in-between ones reach the trajectory.
    const StampedPose& newest = r.trajectory.back();
    server_.publish(pose_, now, foxglove::encodePoseInFrame(now, kWorldFrame, newest.T_W_B));
    server_.publish(tf_, now, foxglove::encodeFrameTransform(now, kWorldFrame, kBaseFrame, newest.T_W_B));
    poses_sent_ = r.trajectory.size();
    if (newest.t_s >= last_trajectory_s_ + 1.0 || final) {
      last_trajectory_s_ = newest.t_s;
      std::vector<Eigen::Isometry3d> poses;
      poses.reserve(r.trajectory.size());
      for (const StampedPose& p : r.trajectory) poses.push_back(p.T_W_B);
      server_.publish(trajectory_, now, foxglove::encodePosesInFrame(now, kWorldFrame, poses));
    }
  }
  if (r.scans.size() > scans_seen_) {
    bool used = false, merged = false;
    for (std::size_t i = scans_seen_; i < r.scans.size(); ++i) {
      used = used || r.scans[i].used;
      merged = merged || r.scans[i].merged;
    }
    scans_seen_ = r.scans.size();
    if (used) server_.publish(scan_, now, foxglove::encodePointCloud(now, kWorldFrame, pipeline.latestScan()));
    if (merged) server_.publish(map_, now, foxglove::encodePointCloud(now, kWorldFrame, pipeline.map()));
  }
  if (r.terrain_models.size() > terrain_models_sent_) {
    terrain_models_sent_ = r.terrain_models.size();
    const TerrainSnapshot& snapshot = r.terrain_models.back();
    const TerrainMesh mesh = snapshot.surface ? terrainMesh(*snapshot.surface) : terrainMesh(*snapshot.paper);
    std::vector<std::array<std::uint32_t, 3>> triangles;
    triangles.reserve(mesh.triangles.size());
    for (const std::array<int, 3>& t : mesh.triangles)
      triangles.push_back(
          {static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]), static_cast<std::uint32_t>(t[2])});
    std::vector<Eigen::Vector4f> colors;
    colors.reserve(mesh.slope_deg.size());
    for (double s : mesh.slope_deg) colors.push_back(slopeColor(s));
    server_.publish(
        terrain_, now,
        foxglove::encodeTerrainSceneUpdate(now, kWorldFrame, "terrain", mesh.vertices_W, triangles, colors));
  }
}

void LivePublisher::publishStatus(const OnlinePipeline& pipeline, const std::string& state,
                                  const std::string& message) {
  const PipelineResult& r = pipeline.result();
  nlohmann::json j = {{"state", state},
                      {"message", message},
                      {"t_s", pipeline.time_s()},
                      {"scans_processed", r.scans.size()},
                      {"scans_used", std::count_if(r.scans.begin(), r.scans.end(), [](auto& s) { return s.used; })},
                      {"scans_merged", std::count_if(r.scans.begin(), r.scans.end(), [](auto& s) { return s.merged; })},
                      {"map_points", pipeline.mapSize()}};
  // The live link as the server sees it: what each client got, lost and has waiting.
  const live::LiveServerStats stats = server_.stats();
  j["clients"] = nlohmann::json::array();
  for (const live::LiveServerClientStats& c : stats.clients)
    j["clients"].push_back({{"address", c.address},
                            {"subscriptions", c.subscriptions},
                            {"messages_sent", c.messages_sent},
                            {"messages_dropped", c.messages_dropped},
                            {"buffered_bytes", c.buffered_bytes},
                            {"max_buffered_bytes", c.max_buffered_bytes}});
  j["refused_connections"] = stats.refused_connections;
  j["protocol_errors"] = stats.protocol_errors;
  for (auto it = r.scans.rbegin(); it != r.scans.rend(); ++it) {
    if (!it->registration) continue;
    const RegistrationResult& reg = *it->registration;
    j["last_registration"] = {{"scan", it->scan_index},           {"accepted", reg.accepted},
                              {"converged", reg.converged},       {"rms_m", reg.rms_m},
                              {"inlier_ratio", reg.inlier_ratio}, {"seconds", it->registration_s}};
    break;
  }
  j["record_dir"] = record_dir_.empty() ? nlohmann::json(nullptr) : nlohmann::json(record_dir_);
  j["scan_requests"] = scan_requests_;
  j["merge_requests"] = merge_requests_;
  j["scan_requested"] = pipeline.scanRequested();
  j["scans_requested"] = nlohmann::json::array();
  j["scans_merged_on_request"] = nlohmann::json::array();
  for (const ScanOutcome& s : r.scans) {
    if (s.requested) j["scans_requested"].push_back(s.scan_index);
    if (s.merged_on_request) j["scans_merged_on_request"].push_back(s.scan_index);
  }
  j["newest_scan"] = nullptr;
  if (!r.scans.empty()) {
    const ScanOutcome& s = r.scans.back();
    j["newest_scan"] = {{"scan", s.scan_index}, {"used", s.used}, {"merged", s.merged}};
  }
  server_.publish(status_, wallTimeNs(), j.dump());
}

void LivePublisher::publishMerge(const OnlinePipeline& pipeline) {
  const std::uint64_t now = wallTimeNs();
  server_.publish(scan_, now, foxglove::encodePointCloud(now, kWorldFrame, pipeline.latestScan()));
  server_.publish(map_, now, foxglove::encodePointCloud(now, kWorldFrame, pipeline.map()));
}

void LivePublisher::setRequestCounts(std::size_t scan_requests, std::size_t merge_requests) {
  scan_requests_ = scan_requests;
  merge_requests_ = merge_requests;
}

}  // namespace tilam::robot

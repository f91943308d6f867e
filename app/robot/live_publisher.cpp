#include "robot/live_publisher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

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

// The JSON channels' schemas use only what Foxglove's viewers parse (docs/architecture.md §Live monitoring):
// one "type" string per property, "properties" on every object, "items" on every array, "required" for the
// fields always sent. A value the robot does not know is left out of the message, never sent as null.
nlohmann::json typed(const char* type, const char* description = nullptr) {
  nlohmann::json j = {{"type", type}};
  if (description != nullptr) j["description"] = description;
  return j;
}

nlohmann::json objectOf(nlohmann::json properties, const std::vector<std::string>& required,
                        const char* description = nullptr) {
  nlohmann::json j = {{"type", "object"}, {"properties", std::move(properties)}, {"required", required}};
  if (description != nullptr) j["description"] = description;
  return j;
}

nlohmann::json arrayOf(nlohmann::json items, const char* description = nullptr) {
  nlohmann::json j = {{"type", "array"}, {"items", std::move(items)}};
  if (description != nullptr) j["description"] = description;
  return j;
}

nlohmann::json imuSchema() {
  nlohmann::json properties = nlohmann::json::object();
  std::vector<std::string> required;
  for (const char* n : {"t_s", "roll_rad", "pitch_rad", "yaw_rad", "wx_rad_s", "wy_rad_s", "wz_rad_s"}) {
    properties[n] = typed("number");
    required.emplace_back(n);
  }
  return objectOf(std::move(properties), required, "an IMU sample: attitude and body rates");
}

nlohmann::json statusSchema() {
  const nlohmann::json registration =
      objectOf({{"scan", typed("integer")},
                {"accepted", typed("boolean")},
                {"converged", typed("boolean")},
                {"rms_m", typed("number")},
                {"inlier_ratio", typed("number")},
                {"seconds", typed("number")}},
               {"scan", "accepted", "converged"}, "the newest ICP run; absent before the first");
  const nlohmann::json client = objectOf(
      {{"address", typed("string")},
       {"subscriptions", typed("integer")},
       {"messages_sent", typed("integer")},
       {"messages_dropped", typed("integer")},
       {"buffered_bytes", typed("integer")},
       {"max_buffered_bytes", typed("integer")}},
      {"address", "subscriptions", "messages_sent", "messages_dropped", "buffered_bytes", "max_buffered_bytes"});
  const nlohmann::json newest_scan =
      objectOf({{"scan", typed("integer")}, {"used", typed("boolean")}, {"merged", typed("boolean")}},
               {"scan", "used", "merged"}, "the newest scan; absent before the first");
  return objectOf({{"state", typed("string", "running, finished, stopped or failed")},
                   {"message", typed("string")},
                   {"t_s", typed("number", "session time of the newest IMU sample processed")},
                   {"scans_processed", typed("integer")},
                   {"scans_used", typed("integer")},
                   {"scans_merged", typed("integer")},
                   {"map_points", typed("integer")},
                   {"last_registration", registration},
                   {"clients", arrayOf(client, "per connected client: what it got, lost and has waiting")},
                   {"refused_connections", typed("integer")},
                   {"protocol_errors", typed("integer")},
                   {"record_dir", typed("string", "the recording's absolute path; absent when not recording")},
                   {"scan_requests", typed("integer")},
                   {"merge_requests", typed("integer")},
                   {"scan_requested", typed("boolean")},
                   {"scans_requested", arrayOf(typed("integer"))},
                   {"scans_merged_on_request", arrayOf(typed("integer"))},
                   {"newest_scan", newest_scan}},
                  {"state", "message", "t_s", "scans_processed", "scans_used", "scans_merged", "map_points", "clients",
                   "refused_connections", "protocol_errors", "scan_requests", "merge_requests", "scan_requested",
                   "scans_requested", "scans_merged_on_request"},
                  "the run's state, counts, the last ICP's quality and the live link");
}

// `value` under `key` when it is finite (nlohmann::json writes NaN and infinities as null); left out otherwise.
void putFinite(nlohmann::json& j, const char* key, double value) {
  if (std::isfinite(value)) j[key] = value;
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
  imu_ = server_.addChannel(jsonChannel(topics::kImu, "tilam.Imu", imuSchema()), live::ChannelOptions{false, 8});
  status_ = server_.addChannel(jsonChannel(topics::kStatus, "tilam.Status", statusSchema()), latched);
}

void LivePublisher::publishImu(const ImuSample& s) {
  const double values[] = {s.t_s,
                           s.attitude.roll_rad,
                           s.attitude.pitch_rad,
                           s.attitude.yaw_rad,
                           s.rate_B_rad_s.x(),
                           s.rate_B_rad_s.y(),
                           s.rate_B_rad_s.z()};
  // Every field is required: a sample with a non-finite value (which the pipeline refuses) is not sent.
  if (!std::all_of(std::begin(values), std::end(values), [](double v) { return std::isfinite(v); })) return;
  const nlohmann::json j = {{"t_s", values[0]},     {"roll_rad", values[1]}, {"pitch_rad", values[2]},
                            {"yaw_rad", values[3]}, {"wx_rad_s", values[4]}, {"wy_rad_s", values[5]},
                            {"wz_rad_s", values[6]}};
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
                      {"t_s", pipeline.time_s()},  // finite: the pipeline refuses non-finite samples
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
  // The optional fields (last_registration, record_dir, newest_scan) are left out when unknown, never null.
  for (auto it = r.scans.rbegin(); it != r.scans.rend(); ++it) {
    if (!it->registration) continue;
    const RegistrationResult& reg = *it->registration;
    nlohmann::json last = {{"scan", it->scan_index}, {"accepted", reg.accepted}, {"converged", reg.converged}};
    putFinite(last, "rms_m", reg.rms_m);
    putFinite(last, "inlier_ratio", reg.inlier_ratio);
    putFinite(last, "seconds", it->registration_s);
    j["last_registration"] = std::move(last);
    break;
  }
  if (!record_dir_.empty()) j["record_dir"] = record_dir_;
  j["scan_requests"] = scan_requests_;
  j["merge_requests"] = merge_requests_;
  j["scan_requested"] = pipeline.scanRequested();
  j["scans_requested"] = nlohmann::json::array();
  j["scans_merged_on_request"] = nlohmann::json::array();
  for (const ScanOutcome& s : r.scans) {
    if (s.requested) j["scans_requested"].push_back(s.scan_index);
    if (s.merged_on_request) j["scans_merged_on_request"].push_back(s.scan_index);
  }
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

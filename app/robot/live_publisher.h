#pragma once
// What tilam-robot streams (docs/architecture.md §Live monitoring): the pipeline's state as Foxglove channels.
//
//   /tilam/pose        foxglove.PoseInFrame    T_W_B at every IMU tick, frame "world" (latched)
//   /tilam/trajectory  foxglove.PosesInFrame   the EKF trajectory so far, once a second (latched)
//   /tf                foxglove.FrameTransform world -> base_link at every tick, base_link -> laser (static)
//   /tilam/scan        foxglove.PointCloud     the newest used scan in "world", field `ground` (latched)
//   /tilam/map         foxglove.PointCloud     the global map after each merge (latched)
//   /tilam/terrain     foxglove.SceneUpdate    the newest terrain model, coloured by slope (latched)
//   /tilam/imu         JSON                    every IMU sample (attitude and rates) whose values are finite
//   /tilam/status      JSON                    run state, counts and the last ICP's quality, once a second (latched)
//
// The JSON channels' schemas use only what Foxglove's viewers parse (one "type" string per property,
// "properties", "items", "required"; docs/architecture.md §Live monitoring). A value the robot does not know is
// left out of the message, never null: record_dir without a recording, newest_scan before the first scan,
// last_registration before the first ICP (and its numbers when not finite).
//
// The services /tilam/scan_now and /tilam/merge_now are robot_services.h's.

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/live/live_server.h"

namespace tilam::robot {

class LivePublisher {
 public:
  /// Adds the channels to `server` (which must outlive the publisher). `record_dir`: the absolute path of the
  /// session being recorded, "" for none (status field record_dir).
  LivePublisher(live::LiveServer& server, const SessionManifest& manifest, std::string record_dir = {});

  void publishImu(const ImuSample& sample);
  /// After the pipeline took input: the new poses, and whatever changed (a scan, the map, a terrain model). The
  /// trajectory goes out once a second of session time, and with `final` (the end of the run) whatever the time.
  void publishPipeline(const OnlinePipeline& pipeline, bool final = false);
  /// After OnlinePipeline::mergeLatest() changed the map: the newest scan and the map.
  void publishMerge(const OnlinePipeline& pipeline);
  /// The service calls granted so far (status fields scan_requests, merge_requests).
  void setRequestCounts(std::size_t scan_requests, std::size_t merge_requests);
  /// The status channel; `state` is "running", "finished", "stopped" or "failed".
  void publishStatus(const OnlinePipeline& pipeline, const std::string& state, const std::string& message = {});

 private:
  live::LiveServer& server_;
  live::ChannelId pose_, trajectory_, tf_, scan_, map_, terrain_, imu_, status_;
  Eigen::Isometry3d T_B_L_;
  std::string record_dir_;
  std::size_t scan_requests_ = 0;
  std::size_t merge_requests_ = 0;
  std::size_t poses_sent_ = 0;
  std::size_t scans_seen_ = 0;
  std::size_t terrain_models_sent_ = 0;
  double last_trajectory_s_ = -1e300;
};

/// Wall-clock time in nanoseconds since the Unix epoch (the log time and stamp of every message).
std::uint64_t wallTimeNs();

}  // namespace tilam::robot

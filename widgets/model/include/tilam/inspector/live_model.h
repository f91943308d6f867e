#pragma once
// What the inspector knows of a robot it watches live: the newest state of each of tilam-robot's topics
// (tilam/foxglove/topics.h), decoded, and its views as scenes -- the same views as for a file, fed by the stream
// (docs/architecture.md §Live monitoring). No Qt, no VTK, no network: the Qt layer feeds it what its
// LiveClient receives.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/core/terrain/terrain_mesh.h"
#include "tilam/core/trajectory.h"
#include "tilam/inspector/scene.h"
#include "tilam/inspector/scenes.h"

namespace tilam::inspector {

/// The robot's /tilam/status message (fields it lacks keep their defaults).
struct RobotStatus {
  std::string state;  ///< "running", "finished", "stopped" or "failed"; empty before the first status
  std::string message;
  double t_s = 0.0;  ///< session time of the robot's newest processed IMU sample
  std::size_t scans_processed = 0;
  std::size_t scans_used = 0;
  std::size_t scans_merged = 0;
  std::size_t map_points = 0;
  std::string record_dir;         ///< where the robot records, on its own file system; empty when it does not
  std::string last_registration;  ///< one line on the newest ICP run; empty before the first
  /// The run is over (the robot serves its final state).
  bool ended() const { return state == "finished" || state == "stopped" || state == "failed"; }
};

/// One consistent picture of the robot. Cheap to copy: the clouds and the mesh are shared and never changed.
struct LiveSnapshot {
  std::string robot;                      ///< the server's name
  std::optional<Eigen::Isometry3d> pose;  ///< newest T_W_B (/tilam/pose)
  /// The path: the newest /tilam/trajectory, then the poses stamped after it (at least 5 cm apart).
  std::vector<Eigen::Vector3d> path_W;
  /// The newest /tilam/trajectory with its attitudes (for the pitch/roll profile). The stream carries no times:
  /// t_s is the pose's index.
  std::shared_ptr<const Trajectory> trajectory;
  std::shared_ptr<const PointCloud> scan_W;      ///< newest used scan in W, label = its ground split
  int scan_index = -1;                           ///< that scan's index (its `scan` field), -1 before
  std::shared_ptr<const PointCloud> map_W;       ///< the global map, label = ground split, line = scan index
  std::shared_ptr<const TerrainMesh> terrain_W;  ///< newest terrain model; slopes recomputed from the mesh
  RobotStatus status;
  std::uint64_t revision = 0;  ///< grows with every change
};

/// The decoded stream. Not thread-safe: one thread applies and reads (the Qt layer guards it).
class LiveModel {
 public:
  /// Takes one message of `topic`. Returns whether it changed the picture (other topics and /tf are ignored:
  /// false). Errors name the topic and the field ("/tilam/map: foxglove.PointCloud: ..."); the picture is then
  /// unchanged.
  Result<bool> apply(std::string_view topic, std::string_view payload);
  void setRobotName(std::string name);
  /// Forgets everything (another robot, or a reconnect to a restarted one).
  void clear();
  const LiveSnapshot& snapshot() const { return snapshot_; }

 private:
  struct TailPose {
    std::uint64_t stamp_ns = 0;
    Eigen::Vector3d x_W;
  };
  LiveSnapshot snapshot_;
  std::vector<TailPose> tail_;  ///< the path's poses from /tilam/pose, not yet in a /tilam/trajectory
};

/// The views of a live robot: Map (the map, path and robot), Scan and Ground (the newest scan), Terrain (the
/// newest model with the path), Trajectory (the path over the map's non-ground points, from above).
/// `mode` colours the clouds (default per view, as for files). Errors: Merge (merges are the robot's, see
/// "Merge now"). Before the data of a view arrives, its scene says what it waits for.
Result<std::vector<Scene>> buildLiveView(const LiveSnapshot& snapshot, ViewKind view,
                                         std::optional<ColorMode> mode = std::nullopt);

}  // namespace tilam::inspector

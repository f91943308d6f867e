#pragma once
// The topics and services of TILAM's live stream (docs/architecture.md §Live monitoring): tilam-robot advertises them,
// the inspector's live mode reads them. One list, so the two ends cannot drift apart.

namespace tilam::foxglove::topics {

inline constexpr const char* kPose = "/tilam/pose";              ///< foxglove.PoseInFrame, T_W_B at every tick
inline constexpr const char* kTrajectory = "/tilam/trajectory";  ///< foxglove.PosesInFrame, the EKF path so far
inline constexpr const char* kTf = "/tf";                        ///< foxglove.FrameTransform
inline constexpr const char* kScan = "/tilam/scan";              ///< foxglove.PointCloud, newest used scan in "world"
inline constexpr const char* kMap = "/tilam/map";                ///< foxglove.PointCloud, the global map
inline constexpr const char* kTerrain = "/tilam/terrain";        ///< foxglove.SceneUpdate, newest terrain model
inline constexpr const char* kImu = "/tilam/imu";                ///< JSON, every IMU sample
inline constexpr const char* kStatus = "/tilam/status";          ///< JSON, the run's state once a second

/// The services (JSON request "{}"; see docs/architecture.md §Live monitoring for the replies).
inline constexpr const char* kScanNowService = "/tilam/scan_now";    ///< use the robot's next scan
inline constexpr const char* kMergeNowService = "/tilam/merge_now";  ///< merge the newest scan into the map now

inline constexpr const char* kWorldFrame = "world";
inline constexpr const char* kBaseFrame = "base_link";
inline constexpr const char* kLaserFrame = "laser";

}  // namespace tilam::foxglove::topics

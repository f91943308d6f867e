#pragma once
// Encoders and decoders of foxglove.* protobuf payloads (see schemas.h for their schemas) from and to TILAM's
// types. Timestamps are nanoseconds since the Unix epoch (google.protobuf.Timestamp on the wire); lengths are
// metres. Every function is pure and thread-safe.
//
// foxglove.PointCloud as written by encodePointCloud: one packed element per point, little-endian, no padding:
//   x, y, z   FLOAT32  coordinates relative to PointCloud.pose (see below)
//   intensity FLOAT32  when the cloud has intensity
//   scan      UINT16   when the cloud has lines and all are <= 65534, else UINT32; -1 ("no line") is the
//                      type's maximum (65535 or 4294967295)
//   ground    UINT8    when the cloud has labels: 1 ground (PointLabel::Ground), 0 non-ground
//                      (PointLabel::NonGround), 255 unknown (PointLabel::Unknown)
// FLOAT32 keeps about 7 significant digits, i.e. only ~0.5 m at UTM northings of 5e6 m, so the coordinates
// are stored relative to an origin -- the floor of the bounding-box centre, in whole metres -- that goes
// into PointCloud.pose (identity orientation); decodePointCloud adds it back.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam::foxglove {

/// A decoded foxglove.PoseInFrame.
struct PoseInFrame {
  std::uint64_t timestamp_ns = 0;
  std::string frame_id;
  Eigen::Isometry3d T_frame_pose = Eigen::Isometry3d::Identity();  ///< the pose expressed in frame_id
};

/// A decoded foxglove.PosesInFrame.
struct PosesInFrame {
  std::uint64_t timestamp_ns = 0;
  std::string frame_id;
  std::vector<Eigen::Isometry3d> T_frame_poses;  ///< each pose expressed in frame_id
};

/// A decoded foxglove.FrameTransform.
struct FrameTransform {
  std::uint64_t timestamp_ns = 0;
  std::string parent_frame_id;
  std::string child_frame_id;
  Eigen::Isometry3d T_parent_child = Eigen::Isometry3d::Identity();  ///< child origin and axes in the parent
};

/// A decoded foxglove.PointCloud; `cloud` holds the points in frame_id (PointCloud.pose applied).
struct StampedPointCloud {
  std::uint64_t timestamp_ns = 0;
  std::string frame_id;
  PointCloud cloud;
};

/// The triangles of one SceneEntity of a decoded foxglove.SceneUpdate, all its TriangleListPrimitives merged.
struct SceneEntityTriangles {
  std::uint64_t timestamp_ns = 0;
  std::string frame_id;
  std::string id;
  std::vector<Eigen::Vector3d> vertices;                ///< in frame_id (each primitive's pose applied)
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< indices into vertices
  std::vector<Eigen::Vector4f> colors_rgba;             ///< per vertex, 0..1; empty when none was given
};

/// A decoded foxglove.SceneUpdate: its entities' triangles (other primitives are ignored).
struct SceneUpdate {
  std::vector<std::string> deleted_ids;  ///< ids of MATCHING_ID deletions
  bool delete_all = false;               ///< an ALL deletion was present
  std::vector<SceneEntityTriangles> entities;
};

/// foxglove.PoseInFrame of the pose T_frame_pose (rotation part must be orthonormal).
std::string encodePoseInFrame(std::uint64_t timestamp_ns, const std::string& frame_id,
                              const Eigen::Isometry3d& T_frame_pose);

/// foxglove.PosesInFrame of several poses in one frame (e.g. a trajectory).
std::string encodePosesInFrame(std::uint64_t timestamp_ns, const std::string& frame_id,
                               const std::vector<Eigen::Isometry3d>& T_frame_poses);

/// foxglove.FrameTransform from parent_frame_id to child_frame_id.
std::string encodeFrameTransform(std::uint64_t timestamp_ns, const std::string& parent_frame_id,
                                 const std::string& child_frame_id, const Eigen::Isometry3d& T_parent_child);

/// foxglove.PointCloud of `cloud` (points in frame_id) in the layout described at the top of this header.
/// Throws std::invalid_argument when cloud.validate() fails or a line index is below -1.
std::string encodePointCloud(std::uint64_t timestamp_ns, const std::string& frame_id, const PointCloud& cloud);

/// foxglove.SceneUpdate with one SceneEntity `entity_id` (frame_locked false, lifetime 0 = until replaced)
/// holding one indexed TriangleListPrimitive; vertices are stored relative to an origin in the primitive's
/// pose, like the point cloud. colors_rgba: one per vertex (0..1), or empty for a single opaque white.
/// Throws std::invalid_argument when a triangle index is out of range, colors_rgba has another size than
/// vertices, or a vertex is not finite.
std::string encodeTerrainSceneUpdate(std::uint64_t timestamp_ns, const std::string& frame_id,
                                     const std::string& entity_id, const std::vector<Eigen::Vector3d>& vertices,
                                     const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                     const std::vector<Eigen::Vector4f>& colors_rgba);

/// Decoders: bytes that do not parse, a missing required field (a pose, a transform's rotation), a zero or
/// non-finite quaternion, an out-of-range timestamp, or an inconsistent layout give an Error naming the
/// message and the field ("foxglove.PointCloud: data is 25 bytes, not a multiple of point_stride 12"). An
/// absent timestamp decodes as 0. Quaternions are normalized.
Result<PoseInFrame> decodePoseInFrame(std::string_view bytes);
Result<PosesInFrame> decodePosesInFrame(std::string_view bytes);
Result<FrameTransform> decodeFrameTransform(std::string_view bytes);

/// Any layout the schema allows: at least two of x, y, z (an absent one is 0), each FLOAT32 or FLOAT64;
/// `intensity` of any numeric type; `ground` and `scan` of any integer type, read back as described at the
/// top of this header (a ground value other than 0 or 1 is Unknown). Other fields are ignored.
Result<StampedPointCloud> decodePointCloud(std::string_view bytes);

/// Triangles of every entity: indices when given (a multiple of three, each in range), else consecutive
/// vertex triples; per-vertex colours, or the single colour repeated, or none.
Result<SceneUpdate> decodeSceneUpdate(std::string_view bytes);

}  // namespace tilam::foxglove

#include "tilam/io/trajectory_export.h"

#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "pose_lines.h"
#include "tilam/core/rotation.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/tum.h"

namespace tilam {
namespace {

Result<std::string> encodeKitti(const Trajectory& trajectory) {
  return io_detail::encodePoseLines(trajectory, "",
                                    {"r00", "r01", "r02", "tx", "r10", "r11", "r12", "ty", "r20", "r21", "r22", "tz"},
                                    ' ', [](const StampedPose& pose, std::vector<double>& v) {
                                      const Eigen::Matrix<double, 3, 4> m = pose.T_W_B.matrix().topRows<3>();
                                      for (int r = 0; r < 3; ++r)
                                        for (int c = 0; c < 4; ++c) v.push_back(m(r, c));
                                    });
}

Result<std::string> encodeCsv(const Trajectory& trajectory) {
  return io_detail::encodePoseLines(
      trajectory, "t_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n",
      {"t_s", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg"}, ',',
      [](const StampedPose& pose, std::vector<double>& v) {
        const Eigen::Vector3d t = pose.T_W_B.translation();
        const EulerZYX e = eulerFromRotation(pose.T_W_B.linear());
        v = {pose.t_s, t.x(), t.y(), t.z(), e.roll_rad * kRadToDeg, e.pitch_rad * kRadToDeg, e.yaw_rad * kRadToDeg};
      });
}

}  // namespace

std::optional<TrajectoryFormat> trajectoryFormatFromPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".tum") return TrajectoryFormat::Tum;
  if (ext == ".kitti") return TrajectoryFormat::Kitti;
  if (ext == ".csv") return TrajectoryFormat::Csv;
  return std::nullopt;
}

std::string_view toString(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::Tum:
      return "tum";
    case TrajectoryFormat::Kitti:
      return "kitti";
    case TrajectoryFormat::Csv:
      break;
  }
  return "csv";
}

std::optional<TrajectoryFormat> trajectoryFormatFromString(std::string_view name) {
  for (TrajectoryFormat f : {TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Csv})
    if (name == toString(f)) return f;
  return std::nullopt;
}

Result<std::string> encodeTrajectory(const Trajectory& trajectory, TrajectoryFormat format) {
  if (trajectory.empty()) return Error("the trajectory is empty, nothing to export");
  switch (format) {
    case TrajectoryFormat::Tum:
      return encodeTum(trajectory);
    case TrajectoryFormat::Kitti:
      return encodeKitti(trajectory);
    case TrajectoryFormat::Csv:
      break;
  }
  return encodeCsv(trajectory);
}

Status writeTrajectory(const std::filesystem::path& path, const Trajectory& trajectory, TrajectoryFormat format) {
  auto text = encodeTrajectory(trajectory, format);
  if (!text) return text.error().withContext(path.string());
  return writeFileAtomically(path, *text);
}

}  // namespace tilam

#pragma once
// Trajectories exported for other tools (the batch side of the GUI's export menu, `tilam export`).
//
// Tum    what tum.h writes: "# timestamp tx ty tz qx qy qz qw", then one pose per line (evo, TUM RGB-D tools).
// Kitti  the KITTI odometry poses format: per pose one line of 12 numbers, the row-major 3x4 matrix [R | t] of
//        T_W_B (r00 r01 r02 tx r10 r11 r12 ty r20 r21 r22 tz), separated by spaces; no header, no times
//        (the pose order is the only clock).
// Csv    header "t_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg", then one pose per line: the session time, the
//        position of B in W (metres) and the attitude in degrees in the Euler convention of rotation.h
//        (R_W_B = Rz(yaw) Ry(pitch) Rx(roll), positive pitch nose down; eulerFromRotation's ranges).
//
// Every number is written in its shortest round-trip decimal form, so the text reads back exactly. The pose
// is T_W_B: the base B in the world W. All functions are thread-safe (no shared state).

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "tilam/core/result.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// File formats of exported trajectories (see the file comment).
enum class TrajectoryFormat { Tum, Kitti, Csv };

/// The format of a file from its extension (case-insensitive): .tum, .kitti, .csv; nullopt for any other,
/// including .txt, which TUM and KITTI files share (name the format then, trajectoryFormatFromString).
std::optional<TrajectoryFormat> trajectoryFormatFromPath(const std::filesystem::path& path);

/// "tum", "kitti", "csv".
std::string_view toString(TrajectoryFormat format);

/// The format named `name` as toString writes it; nullopt for any other text.
std::optional<TrajectoryFormat> trajectoryFormatFromString(std::string_view name);

/// The file content of `trajectory` in `format`. Errors: an empty trajectory ("the trajectory is empty,
/// nothing to export"), a non-finite value or a time that is not after the one before (naming the pose).
Result<std::string> encodeTrajectory(const Trajectory& trajectory, TrajectoryFormat format);

/// encodeTrajectory written atomically (atomic_file.h) to `path`; errors are prefixed with the path. On any
/// error an existing file at `path` is left as it was.
[[nodiscard]] Status writeTrajectory(const std::filesystem::path& path, const Trajectory& trajectory,
                                     TrajectoryFormat format);

}  // namespace tilam

#pragma once
// Trajectories in the TUM RGB-D format (what evo, rpg_trajectory_evaluation and most SLAM papers use):
// one pose per line, `timestamp tx ty tz qx qy qz qw`, separated by spaces or tabs; lines starting with '#'
// and blank lines are skipped. The pose is T_W_B (translation in metres, rotation as a unit quaternion).
// Thread-safe.

#include <filesystem>
#include <string>

#include "tilam/core/result.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// Reads a TUM file. Each quaternion is normalised; a zero-length or non-finite one is an error, as are a
/// wrong number of values and times that do not increase strictly ("traj.txt:5: ...").
Result<Trajectory> readTum(const std::filesystem::path& path);

/// The text of a TUM file: a '#' header line, then one line per pose with the shortest exact decimal form of
/// every number; quaternions have qw >= 0. Errors name the pose of a non-finite value or of a time that is not
/// after the one before ("pose 3: qx is not finite").
Result<std::string> encodeTum(const Trajectory& trajectory);

/// encodeTum written atomically (atomic_file.h); errors are prefixed with the path.
[[nodiscard]] Status writeTum(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace tilam

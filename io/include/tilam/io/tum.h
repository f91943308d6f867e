#pragma once
// Trajectories in the TUM RGB-D format (what evo, rpg_trajectory_evaluation and most SLAM papers use):
// one pose per line, `timestamp tx ty tz qx qy qz qw`, separated by spaces or tabs; lines starting with '#'
// and blank lines are skipped. The pose is T_W_B (translation in metres, rotation as a unit quaternion).
// Thread-safe.

#include <filesystem>

#include "tilam/core/result.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// Reads a TUM file. Each quaternion is normalised; a zero-length or non-finite one is an error, as are a
/// wrong number of values and times that do not increase strictly ("traj.txt:5: ...").
Result<Trajectory> readTum(const std::filesystem::path& path);

/// Writes a TUM file atomically: a '#' header line, then one line per pose with the shortest exact decimal
/// form of every number; quaternions have qw >= 0. Errors for non-finite values or unsorted times.
[[nodiscard]] Status writeTum(const std::filesystem::path& path, const Trajectory& trajectory);

}  // namespace tilam

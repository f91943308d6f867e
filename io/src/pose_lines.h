#pragma once
// Internal: the text of a trajectory as one line of numbers per pose, shared by the TUM, KITTI and CSV writers
// (tum.cpp, trajectory_export.cpp). Not installed; not part of the public API.

#include <string>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/core/trajectory.h"

namespace tilam::io_detail {

/// The numbers of one pose's line, in column order (values.size() == columns.size() on return).
using PoseLineValues = void (*)(const StampedPose& pose, std::vector<double>& values);

/// `header`, then one line per pose: the numbers of `values` in shortest round-trip form (exact), separated by
/// `separator`. Errors name the pose and the column of a non-finite number ("pose 3: qx is not finite") and a
/// time that is not after the pose before.
Result<std::string> encodePoseLines(const Trajectory& trajectory, std::string header,
                                    const std::vector<const char*>& columns, char separator, PoseLineValues values);

}  // namespace tilam::io_detail

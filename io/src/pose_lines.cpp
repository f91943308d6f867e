#include "pose_lines.h"

#include <cmath>
#include <stdexcept>

#include "text.h"

namespace tilam::io_detail {

Result<std::string> encodePoseLines(const Trajectory& trajectory, std::string header,
                                    const std::vector<const char*>& columns, char separator, PoseLineValues values) {
  std::string out = std::move(header);
  std::vector<double> v;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& pose = trajectory[i];
    v.clear();
    values(pose, v);
    if (v.size() != columns.size()) throw std::logic_error("encodePoseLines: values and columns differ in size");
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!std::isfinite(v[k])) return Error("pose " + std::to_string(i) + ": " + columns[k] + " is not finite");
      if (k > 0) out += separator;
      appendDouble(out, v[k]);
    }
    if (i > 0 && !(pose.t_s > trajectory[i - 1].t_s))
      return Error("pose " + std::to_string(i) + ": time is not after the pose before; times must increase strictly");
    out += '\n';
  }
  return out;
}

}  // namespace tilam::io_detail

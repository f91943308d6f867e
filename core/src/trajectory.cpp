#include "tilam/core/trajectory.h"

namespace tilam {

double pathLength(const Trajectory& trajectory) {
  double length = 0.0;
  for (std::size_t i = 1; i < trajectory.size(); ++i)
    length += (trajectory[i].T_W_B.translation() - trajectory[i - 1].T_W_B.translation()).norm();
  return length;
}

}  // namespace tilam

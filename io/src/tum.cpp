#include "tilam/io/tum.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "text.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

constexpr const char* kTumColumns[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};

}  // namespace

Result<Trajectory> readTum(const std::filesystem::path& path) {
  auto text = readWholeFile(path);
  if (!text) return text.error();
  const std::string source = path.string();
  Trajectory trajectory;
  io_detail::LineReader reader(*text);
  std::string_view line;
  std::size_t previous_line = 0;
  while (reader.next(line)) {
    const std::vector<std::string_view> tokens = io_detail::splitWhitespace(line);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const std::string here = io_detail::at(source, reader.lineNumber());
    if (tokens.size() != 8)
      return Error(here + "expected 8 values (timestamp tx ty tz qx qy qz qw), found " + std::to_string(tokens.size()));
    double v[8];
    for (int i = 0; i < 8; ++i) {
      const auto value = io_detail::parseDouble(tokens[i]);
      if (!value || !std::isfinite(*value))
        return Error(here + kTumColumns[i] + ": expected a " + (value ? "finite " : "") + "number, found " +
                     io_detail::quoted(tokens[i]));
      v[i] = *value;
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (!(norm > 1e-12) || !std::isfinite(norm)) {
      std::string length;
      io_detail::appendDouble(length, norm);
      return Error(here + "the quaternion (qx qy qz qw) has length " + length + ", cannot normalise it");
    }
    q.coeffs() /= norm;
    if (!trajectory.empty() && !(v[0] > trajectory.back().t_s)) {
      std::string a, b;
      io_detail::appendDouble(a, v[0]);
      io_detail::appendDouble(b, trajectory.back().t_s);
      return Error(here + "timestamp " + a + " is not after " + b + " on line " + std::to_string(previous_line) +
                   "; times must increase strictly");
    }
    StampedPose pose;
    pose.t_s = v[0];
    pose.T_W_B.linear() = q.toRotationMatrix();
    pose.T_W_B.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    trajectory.push_back(pose);
    previous_line = reader.lineNumber();
  }
  return trajectory;
}

Status writeTum(const std::filesystem::path& path, const Trajectory& trajectory) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& pose = trajectory[i];
    Eigen::Quaterniond q(Eigen::Matrix3d(pose.T_W_B.linear()));
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d t = pose.T_W_B.translation();
    const double v[8] = {pose.t_s, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    for (int k = 0; k < 8; ++k) {
      if (!std::isfinite(v[k]))
        return Error(path.string() + ": pose " + std::to_string(i) + ": " + kTumColumns[k] + " is not finite");
      if (k > 0) out += ' ';
      io_detail::appendDouble(out, v[k]);
    }
    if (i > 0 && !(pose.t_s > trajectory[i - 1].t_s))
      return Error(path.string() + ": pose " + std::to_string(i) +
                   ": time is not after the pose before; times "
                   "must increase strictly");
    out += '\n';
  }
  return writeFileAtomically(path, out);
}

}  // namespace tilam

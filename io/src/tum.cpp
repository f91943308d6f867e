#include "tilam/io/tum.h"

#include <cmath>
#include <iterator>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "pose_lines.h"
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

Result<std::string> encodeTum(const Trajectory& trajectory) {
  return io_detail::encodePoseLines(trajectory, "# timestamp tx ty tz qx qy qz qw\n",
                                    {std::begin(kTumColumns), std::end(kTumColumns)}, ' ',
                                    [](const StampedPose& pose, std::vector<double>& v) {
                                      Eigen::Quaterniond q(Eigen::Matrix3d(pose.T_W_B.linear()));
                                      if (q.w() < 0.0) q.coeffs() = -q.coeffs();
                                      const Eigen::Vector3d t = pose.T_W_B.translation();
                                      v = {pose.t_s, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
                                    });
}

Status writeTum(const std::filesystem::path& path, const Trajectory& trajectory) {
  auto text = encodeTum(trajectory);
  if (!text) return text.error().withContext(path.string());
  return writeFileAtomically(path, *text);
}

}  // namespace tilam

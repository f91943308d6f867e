#include "tilam/io/transform_file.h"

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/SVD>

#include "text.h"
#include "tilam/io/atomic_file.h"

namespace tilam {

Result<Eigen::Matrix3d> nearestRotation(const Eigen::Matrix3d& R, double tolerance, std::string_view what) {
  if (!R.allFinite()) return Error(std::string(what) + ": rotation has non-finite entries");
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > tolerance || R.determinant() <= 0.0)
    return Error(std::string(what) + ": not a rotation (|R^T R - I| = " + std::to_string(orthogonality) +
                 ", det = " + std::to_string(R.determinant()) + ")");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return Eigen::Matrix3d(svd.matrixU() * svd.matrixV().transpose());
}

Result<Eigen::Isometry3d> parseTransform(std::string_view text, std::string_view source) {
  std::vector<double> values;
  io_detail::LineReader lines(text);
  std::string_view line;
  while (lines.next(line)) {
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    std::string cleaned(line);
    for (char& c : cleaned) {
      if (c == ',' || c == ';' || c == '[' || c == ']') c = ' ';
    }
    for (std::string_view token : io_detail::splitWhitespace(cleaned)) {
      const auto v = io_detail::parseDouble(token);
      if (!v || !std::isfinite(*v))
        return Error(std::string(source) + ":" + std::to_string(lines.lineNumber()) + ": expected a number, found " +
                     io_detail::quoted(token));
      values.push_back(*v);
    }
  }
  if (values.size() != 16)
    return Error(std::string(source) + ": expected 16 numbers (a 4x4 matrix), found " + std::to_string(values.size()));
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = values[static_cast<std::size_t>(4 * r + c)];
  }
  if (!M.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9))
    return Error(std::string(source) + ": the last row must be 0 0 0 1");
  Result<Eigen::Matrix3d> R = nearestRotation(M.topLeftCorner<3, 3>(), 1e-4, source);
  if (!R) return R.error();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = *R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

Result<Eigen::Isometry3d> readTransformFile(const std::filesystem::path& path) {
  Result<std::string> text = readWholeFile(path);
  if (!text) return text.error();
  return parseTransform(*text, path.string());
}

std::string formatTransform(const Eigen::Isometry3d& T) {
  std::string out;
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (c > 0) out += ' ';
      io_detail::appendDouble(out, M(r, c));
    }
    out += '\n';
  }
  return out;
}

Status writeTransformFile(const std::filesystem::path& path, const Eigen::Isometry3d& T) {
  return writeFileAtomically(path, formatTransform(T));
}

}  // namespace tilam

// Text point clouds (see cloud_readers.h): CSV/XYZ/TXT with or without a header line, and 3DTK's uos scans and
// poses.

#include <algorithm>
#include <cctype>
#include <cmath>

#include "cloud_formats.h"
#include "text.h"
#include "tilam/core/rotation.h"
#include "tilam/io/atomic_file.h"

namespace tilam {

using io_detail::at;
using io_detail::quoted;

namespace {

bool isBlankOrComment(std::string_view line) {
  const std::size_t first = line.find_first_not_of(" \t");
  return first == std::string_view::npos || line[first] == '#';
}

std::string_view trim(std::string_view s) {
  const std::size_t first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const std::size_t last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// The fields of a line: split at commas (each field trimmed) or at runs of whitespace.
void splitFields(std::string_view line, bool comma, std::vector<std::string_view>& out) {
  if (!comma) {
    out = io_detail::splitWhitespace(line);
    return;
  }
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(',', start);
    out.push_back(trim(line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
}

// A header name made comparable: CloudCompare's leading "//" removed, lower case.
std::string normalisedName(std::string_view name) {
  if (name.substr(0, 2) == "//") name.remove_prefix(2);
  std::string out(trim(name));
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// CSV / XYZ / TXT

Status io_detail::parseTextCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                 LoadedCloud& out) {
  LineReader reader(bytes);
  std::string_view line;
  while (reader.next(line) && isBlankOrComment(line)) {
  }
  if (reader.lineNumber() == 0 || isBlankOrComment(line)) return Status::ok();  // no data: "no points"

  const bool comma = line.find(',') != std::string_view::npos;
  std::vector<std::string_view> fields;
  splitFields(line, comma, fields);
  bool all_numbers = true;
  for (std::string_view f : fields) all_numbers = all_numbers && parseDouble(f).has_value();

  // Column index and display name of x, y, z and (optionally) intensity.
  std::size_t column[4] = {0, 1, 2, 0};
  std::string name[4] = {"x", "y", "z", "intensity"};
  bool with_intensity = false;
  const std::size_t columns = fields.size();
  const std::size_t first_line = reader.lineNumber();
  if (!all_numbers) {
    const char* wanted[3] = {"x", "y", "z"};
    bool found[4] = {false, false, false, false};
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string n = normalisedName(fields[c]);
      int role = -1;
      for (int r = 0; r < 3; ++r)
        if (n == wanted[r]) role = r;
      if (n == "intensity" || n == "scalar_intensity" || n == "reflectance") role = 3;
      if (role < 0) continue;
      if (found[role])
        return Error(at(source, first_line) + "header: column " + quoted(fields[c]) + " (column " +
                     std::to_string(c + 1) + ") repeats column " + std::to_string(column[role] + 1));
      found[role] = true;
      column[role] = c;
      name[role] = std::string(fields[c]);
    }
    for (int r = 0; r < 3; ++r)
      if (!found[r])
        return Error(at(source, first_line) + "header: expected columns x, y and z, found no column '" + wanted[r] +
                     "' in " + quoted(line, 80));
    with_intensity = found[3];
  } else if (columns < 3) {
    return Error(at(source, first_line) + "expected at least 3 columns (x y z), found " + std::to_string(columns));
  }

  std::size_t point = 0;
  const auto parseRow = [&](std::size_t line_no) -> Status {
    const std::string here = at(source, line_no);
    if (fields.size() != columns)
      return Error(here + "expected " + std::to_string(columns) + " columns (as on line " + std::to_string(first_line) +
                   "), found " + std::to_string(fields.size()));
    double v[4] = {0.0, 0.0, 0.0, 0.0};
    for (int r = 0; r < (with_intensity ? 4 : 3); ++r) {
      const auto value = parseDouble(fields[column[r]]);
      if (!value)
        return Error(here + "column '" + name[r] + "': expected a number, found " + quoted(fields[column[r]]));
      v[r] = *value;
    }
    const Eigen::Vector3d p(v[0], v[1], v[2]);
    const float intensity = static_cast<float>(v[3]);
    if (with_intensity && std::isfinite(v[3]) && !std::isfinite(intensity))
      return Error(here + "column '" + name[3] + "': " + quoted(fields[column[3]]) + " does not fit a float");
    auto keep = keepFinite(p, with_intensity ? &intensity : nullptr, options, out,
                           [&] { return here + "point " + std::to_string(point) + ": "; });
    ++point;
    if (!keep) return keep.error();
    if (*keep) {
      out.cloud.points.push_back(p);
      if (with_intensity) out.cloud.intensity.push_back(intensity);
    }
    return Status::ok();
  };

  if (all_numbers) TILAM_RETURN_IF_ERROR(parseRow(first_line));
  while (reader.next(line)) {
    if (isBlankOrComment(line)) continue;
    splitFields(line, comma, fields);
    TILAM_RETURN_IF_ERROR(parseRow(reader.lineNumber()));
  }
  out.num_records = point;
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------------------
// 3DTK uos

Eigen::Matrix3d uosAxesToOurs() {
  Eigen::Matrix3d A;
  A << 0, 0, 1,  //
      -1, 0, 0,  //
      0, 1, 0;
  return A;
}

Eigen::Vector3d pointFromUos(const Eigen::Vector3d& p_3dtk_cm) {
  return Eigen::Vector3d(p_3dtk_cm.z(), -p_3dtk_cm.x(), p_3dtk_cm.y()) / 100.0;
}

Eigen::Isometry3d uosPoseToOurs(const Eigen::Vector3d& position_3dtk_cm, const Eigen::Vector3d& theta_3dtk_deg) {
  const Eigen::Vector3d theta_rad = theta_3dtk_deg * kDegToRad;
  // EulerToMatrix4 of 3DTK's globals.icc, written as a product of textbook rotations.
  const Eigen::Matrix3d M = (Eigen::AngleAxisd(theta_rad.x(), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(theta_rad.y(), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(theta_rad.z(), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  const Eigen::Matrix3d A = uosAxesToOurs();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = A * M * A.transpose();
  T.translation() = pointFromUos(position_3dtk_cm);
  return T;
}

Status io_detail::parseUosCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                LoadedCloud& out) {
  const double min2 = options.uos_min_range_cm * options.uos_min_range_cm;
  const double max2 = options.uos_max_range_cm * options.uos_max_range_cm;
  LineReader reader(bytes);
  std::string_view line;
  std::size_t point = 0;
  bool first = true;
  out.cloud.points.reserve(bytes.size() / 24);
  while (reader.next(line)) {
    const std::vector<std::string_view> t = splitWhitespace(line);
    if (t.empty()) continue;
    const std::string here = at(source, reader.lineNumber());
    // The old uos header "W x H" (3DTK's uosHeaderTest), on the first line only.
    const auto digits = [](std::string_view s) {
      return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
    };
    if (first && t.size() == 3 && digits(t[0]) && t[1] == "x" && digits(t[2])) {
      first = false;
      continue;
    }
    first = false;
    if (t.size() != 3) return Error(here + "expected 3 values (x y z in cm), found " + std::to_string(t.size()));
    double v[3];
    for (int c = 0; c < 3; ++c) {
      const auto value = parseDouble(t[c]);
      if (!value)
        return Error(here + "column '" + std::string(1, static_cast<char>('x' + c)) + "': expected a number, found " +
                     quoted(t[c]));
      v[c] = *value;
    }
    const Eigen::Vector3d p_cm(v[0], v[1], v[2]);
    auto keep = keepFinite(p_cm, nullptr, options, out, [&] { return here + "point " + std::to_string(point) + ": "; });
    ++point;
    if (!keep) return keep.error();
    if (!*keep) continue;
    if (options.uos_range_filter) {
      const double r2 = p_cm.squaredNorm();  // 3DTK's CheckerRangeMin/Max: r^2 > min^2 and r^2 < max^2
      if (!(r2 > min2 && r2 < max2)) {
        ++out.num_skipped_range;
        continue;
      }
    }
    out.cloud.points.push_back(pointFromUos(p_cm));
  }
  out.num_records = point;
  return Status::ok();
}

Result<Eigen::Isometry3d> parseUosPose(std::string_view bytes, std::string_view source) {
  const char* expected = "6 numbers (x y z in cm, then theta_x theta_y theta_z in degrees)";
  double v[6];
  std::size_t n = 0;
  io_detail::LineReader reader(bytes);
  std::string_view line;
  while (reader.next(line)) {
    for (std::string_view token : io_detail::splitWhitespace(line)) {
      const std::string here = at(source, reader.lineNumber());
      if (n == 6) return Error(here + "expected " + expected + ", found a 7th value " + quoted(token));
      const auto value = io_detail::parseDouble(token);
      if (!value || !std::isfinite(*value)) return Error(here + "expected a finite number, found " + quoted(token));
      v[n++] = *value;
    }
  }
  if (n != 6) return Error(std::string(source) + ": expected " + expected + ", found " + std::to_string(n));
  return uosPoseToOurs(Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5]));
}

Result<Eigen::Isometry3d> readUosPose(const std::filesystem::path& path) {
  auto bytes = readWholeFile(path);
  if (!bytes) return bytes.error();
  return parseUosPose(*bytes, path.string());
}

}  // namespace tilam

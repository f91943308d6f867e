// Point cloud files (see cloud_readers.h): format dispatch, the PCD and KITTI readers, and the writers. PLY is
// in ply.cpp, the text formats (CSV/XYZ, 3DTK uos) in cloud_text.cpp.

#include "tilam/io/cloud_readers.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "cloud_formats.h"
#include "pcd_codec.h"
#include "text.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/pcd.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "KITTI .bin data is read little-endian");

namespace tilam {

namespace {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string number(double v) {
  std::string s;
  io_detail::appendDouble(s, v);
  return s;
}

}  // namespace

std::optional<CloudFormat> cloudFormatFromPath(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".pcd") return CloudFormat::Pcd;
  if (ext == ".ply") return CloudFormat::Ply;
  if (ext == ".bin") return CloudFormat::KittiBin;
  if (ext == ".3d") return CloudFormat::Uos3d;
  if (ext == ".csv" || ext == ".xyz" || ext == ".txt") return CloudFormat::Csv;
  return std::nullopt;
}

std::string_view toString(CloudFormat format) {
  switch (format) {
    case CloudFormat::Pcd:
      return "pcd";
    case CloudFormat::Ply:
      return "ply";
    case CloudFormat::KittiBin:
      return "kitti_bin";
    case CloudFormat::Uos3d:
      return "uos_3d";
    case CloudFormat::Csv:
      return "csv";
  }
  return "unknown";
}

std::optional<CloudFormat> cloudFormatFromString(std::string_view name) {
  for (CloudFormat f :
       {CloudFormat::Pcd, CloudFormat::Ply, CloudFormat::KittiBin, CloudFormat::Uos3d, CloudFormat::Csv})
    if (toString(f) == name) return f;
  return std::nullopt;
}

Status CloudReadOptions::validate() const {
  if (!std::isfinite(uos_min_range_cm) || uos_min_range_cm < 0.0)
    return Error("cloud read options: uos_min_range_cm must be finite and >= 0, is " + number(uos_min_range_cm));
  if (!std::isfinite(uos_max_range_cm) || !(uos_max_range_cm > uos_min_range_cm))
    return Error("cloud read options: uos_max_range_cm must be finite and > uos_min_range_cm (" +
                 number(uos_min_range_cm) + "), is " + number(uos_max_range_cm));
  return Status::ok();
}

Result<bool> io_detail::keepNonFinite(const Eigen::Vector3d& p, const float* intensity, const CloudReadOptions& options,
                                      LoadedCloud& out, const std::string& place) {
  if (options.skip_non_finite) {
    ++out.num_skipped_non_finite;
    return false;
  }
  std::string found = "x y z = " + number(p.x()) + " " + number(p.y()) + " " + number(p.z());
  if (intensity != nullptr) found += ", intensity = " + number(*intensity);
  return Error(place + "expected finite values, found " + found +
               " (CloudReadOptions::skip_non_finite drops such points)");
}

Result<LoadedCloud> parsePointCloud(std::string_view bytes, std::string_view source, CloudFormat format,
                                    const CloudReadOptions& options) {
  if (auto s = options.validate(); !s) return s.error().withContext(std::string(source));
  LoadedCloud out;
  out.format = format;
  Status status;
  switch (format) {
    case CloudFormat::Pcd:
      status = io_detail::parsePcdCloud(bytes, source, options, out);
      out.frame_note = "PCD: metres, frame of the file";
      break;
    case CloudFormat::Ply:
      status = io_detail::parsePlyCloud(bytes, source, options, out);
      out.frame_note = "PLY: frame and unit of the file (metres assumed)";
      break;
    case CloudFormat::KittiBin:
      status = io_detail::parseKittiCloud(bytes, source, options, out);
      out.frame_note = "KITTI: metres, Velodyne frame (x forward, y left, z up)";
      break;
    case CloudFormat::Uos3d:
      status = io_detail::parseUosCloud(bytes, source, options, out);
      out.frame_note =
          "3DTK uos: converted from centimetres, left-handed x right / y up / z forward, to metres, x forward / "
          "y left / z up";
      break;
    case CloudFormat::Csv:
      status = io_detail::parseTextCloud(bytes, source, options, out);
      out.frame_note = "text: frame and unit of the file (metres assumed)";
      break;
  }
  if (!status) return status.error();
  if (out.cloud.empty()) {
    std::string why = std::to_string(out.num_records) + " record(s)";
    if (out.num_skipped_non_finite != 0) why += ", " + std::to_string(out.num_skipped_non_finite) + " non-finite";
    if (out.num_skipped_range != 0) why += ", " + std::to_string(out.num_skipped_range) + " out of the range filter";
    return Error(std::string(source) + ": no points (" + why + ")");
  }
  return out;
}

Result<LoadedCloud> readPointCloud(const std::filesystem::path& path, const CloudReadOptions& options) {
  std::optional<CloudFormat> format = options.format ? options.format : cloudFormatFromPath(path);
  if (!format)
    return Error(path.string() + ": unknown point cloud extension '" + path.extension().string() +
                 "' (expected .pcd, .ply, .bin, .3d, .csv, .xyz or .txt, or set CloudReadOptions::format)");
  auto bytes = readWholeFile(path);
  if (!bytes) return bytes.error();
  return parsePointCloud(*bytes, path.string(), *format, options);
}

// ---------------------------------------------------------------------------------------------------------
// PCD, through the codec of pcd.h

Status io_detail::parsePcdCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                LoadedCloud& out) {
  auto header = parsePcdHeader(bytes, source);
  if (!header) return header.error();
  const PcdHeader& h = *header;
  const std::string src(source);

  const auto field = [&](const char* name) -> Result<std::optional<std::size_t>> {
    const auto f = h.findField(name);
    if (f && h.fields[*f].count != 1)
      return Error(src + ": field '" + name + "' has COUNT " + std::to_string(h.fields[*f].count) + ", expected 1");
    return f;
  };
  // Integer fields only: a float "ground" (e.g. a probability) is not a label and is ignored.
  const auto integerField = [&](const char* name) -> Result<std::optional<std::size_t>> {
    auto f = field(name);
    if (f && *f && h.fields[**f].type == 'F') return std::optional<std::size_t>();
    return f;
  };
  std::optional<std::size_t> xyz[3];
  for (int k = 0; k < 3; ++k) {
    const char* name = k == 0 ? "x" : k == 1 ? "y" : "z";
    auto f = field(name);
    if (!f) return f.error();
    if (!*f) {
      std::string listed;
      for (const PcdField& pf : h.fields) listed += " " + pf.name;
      return Error(src + ": no field '" + name + "' (FIELDS:" + listed + "); a point cloud needs x y z");
    }
    xyz[k] = *f;
  }
  auto intensity = field("intensity");
  auto line = integerField("line");
  auto true_ground = integerField("true_ground");
  auto ground = integerField("ground");
  for (const auto* r : {&intensity, &line, &true_ground, &ground})
    if (!*r) return r->error();
  const std::optional<std::size_t> label = *true_ground ? *true_ground : *ground;

  std::vector<std::size_t> wanted = {*xyz[0], *xyz[1], *xyz[2]};
  const std::size_t c_intensity = wanted.size();
  if (*intensity) wanted.push_back(**intensity);
  const std::size_t c_line = wanted.size();
  if (*line) wanted.push_back(**line);
  const std::size_t c_label = wanted.size();
  if (label) wanted.push_back(*label);
  auto decoded = decodePcdColumns(bytes, source, h, std::move(wanted));
  if (!decoded) return decoded.error();
  const PcdColumns& c = *decoded;

  const std::size_t n = static_cast<std::size_t>(h.points);
  out.num_records = n;
  PointCloud& cloud = out.cloud;
  cloud.points.reserve(n);
  if (*intensity) cloud.intensity.reserve(n);
  if (*line) cloud.line.reserve(n);
  if (label) cloud.label.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(c.values[0][i], c.values[1][i], c.values[2][i]);
    float value = 0.0f;
    if (*intensity) {
      const double v = c.values[c_intensity][i];
      value = static_cast<float>(v);
      if (std::isfinite(v) && !std::isfinite(value))
        return Error(pcdPlace(source, h, c, i, **intensity) + "intensity " + number(v) + " does not fit a float");
    }
    auto keep =
        keepFinite(p, *intensity ? &value : nullptr, options, out, [&] { return pcdPlace(source, h, c, i, *xyz[0]); });
    if (!keep) return keep.error();
    if (!*keep) continue;
    cloud.points.push_back(p);
    if (*intensity) cloud.intensity.push_back(value);
    if (*line) {
      const double v = c.values[c_line][i];
      if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max())
        return Error(pcdPlace(source, h, c, i, **line) + "line " + number(v) + " does not fit a 32-bit integer");
      cloud.line.push_back(static_cast<std::int32_t>(v));
    }
    if (label) {
      const double v = c.values[c_label][i];
      if (v == 1.0) {
        cloud.label.push_back(PointLabel::Ground);
      } else if (v == 0.0) {
        cloud.label.push_back(PointLabel::NonGround);
      } else if (v == 255.0 || v == -1.0) {
        cloud.label.push_back(PointLabel::Unknown);
      } else {
        return Error(pcdPlace(source, h, c, i, *label) + h.fields[*label].name + " is " + number(v) +
                     ", expected 1 (ground), 0 (not ground), 255 or -1 (unknown)");
      }
    }
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------------------
// KITTI Velodyne .bin

Status io_detail::parseKittiCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                  LoadedCloud& out) {
  constexpr std::size_t kRecord = 16;  // float32 x, y, z, reflectance
  const std::size_t n = bytes.size() / kRecord;
  if (bytes.size() % kRecord != 0)
    return Error(std::string(source) + ": byte " + std::to_string(n * kRecord) +
                 ": truncated record: expected 16-byte records (float32 x y z reflectance), the last one has " +
                 std::to_string(bytes.size() % kRecord) + " byte(s) (file size " + std::to_string(bytes.size()) + ")");
  out.num_records = n;
  out.cloud.points.reserve(n);
  out.cloud.intensity.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    float v[4];
    std::memcpy(v, bytes.data() + i * kRecord, sizeof(v));
    const Eigen::Vector3d p(v[0], v[1], v[2]);
    auto keep = keepFinite(p, &v[3], options, out, [&] {
      return std::string(source) + ": byte " + std::to_string(i * kRecord) + ": point " + std::to_string(i) + ": ";
    });
    if (!keep) return keep.error();
    if (!*keep) continue;
    out.cloud.points.push_back(p);
    out.cloud.intensity.push_back(v[3]);
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------------------
// Writers

namespace {

bool needsDouble(const PointCloud& cloud) {
  for (const Eigen::Vector3d& p : cloud.points)
    if (p.cwiseAbs().maxCoeff() > kMaxFloatCoordinate_m) return true;
  return false;
}

void appendFloat(std::string& out, float value) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, ec == std::errc() ? ptr : buffer);
}

std::string encodeText(const PointCloud& cloud, TextSeparator separator) {
  const char sep = separator == TextSeparator::Comma ? ',' : ' ';
  const bool with_intensity = cloud.hasIntensity();
  std::string out;
  if (separator == TextSeparator::Comma || with_intensity)
    out += with_intensity ? std::string("x") + sep + "y" + sep + "z" + sep + "intensity\n"
                          : std::string("x") + sep + "y" + sep + "z\n";
  out.reserve(out.size() + cloud.size() * (with_intensity ? 64 : 56));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    io_detail::appendDouble(out, p.x());
    out += sep;
    io_detail::appendDouble(out, p.y());
    out += sep;
    io_detail::appendDouble(out, p.z());
    if (with_intensity) {
      out += sep;
      appendFloat(out, cloud.intensity[i]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace

Result<std::string> encodePointCloud(const PointCloud& cloud, CloudFormat format, TextSeparator separator,
                                     const CloudWriteOptions& options) {
  if (auto s = cloud.validate(); !s) return s.error();
  for (std::size_t i = 0; i < cloud.intensity.size(); ++i)
    if (!std::isfinite(cloud.intensity[i]))
      return Error("point cloud: point " + std::to_string(i) + ": intensity " + number(cloud.intensity[i]) +
                   " is not finite");
  const bool double_xyz = needsDouble(cloud);
  switch (format) {
    case CloudFormat::Pcd: {
      const char* label_field = options.label_field == LabelField::Ground ? "ground" : "true_ground";
      auto bytes = io_detail::encodePcd(
          cloud, {}, double_xyz ? io_detail::PcdCoordinates::Double : io_detail::PcdCoordinates::Float, label_field);
      if (!bytes) return bytes.error();
      return std::move(*bytes);
    }
    case CloudFormat::Ply:
      return io_detail::encodePly(cloud, double_xyz);
    case CloudFormat::Csv:
      return encodeText(cloud, separator);
    case CloudFormat::KittiBin:
    case CloudFormat::Uos3d:
      break;
  }
  return Error("point cloud: writing " + std::string(toString(format)) + " files is not supported");
}

Status writePointCloud(const std::filesystem::path& path, const PointCloud& cloud, const CloudWriteOptions& options) {
  const std::string ext = lowerExtension(path);
  std::optional<CloudFormat> format;
  TextSeparator separator = TextSeparator::Space;
  if (ext == ".pcd") {
    format = CloudFormat::Pcd;
  } else if (ext == ".ply") {
    format = CloudFormat::Ply;
  } else if (ext == ".xyz" || ext == ".txt") {
    format = CloudFormat::Csv;
  } else if (ext == ".csv") {
    format = CloudFormat::Csv;
    separator = TextSeparator::Comma;
  } else {
    return Error(path.string() + ": cannot write point clouds with extension '" + path.extension().string() +
                 "' (expected .pcd, .ply, .xyz, .txt or .csv)");
  }
  auto bytes = encodePointCloud(cloud, *format, separator, options);
  if (!bytes) return bytes.error().withContext(path.string());
  return writeFileAtomically(path, *bytes);
}

}  // namespace tilam

// PCD reading and writing (see pcd.h). The codec is our own so that every size is checked before use, bad
// values are errors (PCL's ascii reader turns "abc" into 0) and nothing is printed; liblzf (the library PCL's
// own LZF code comes from) expands binary_compressed files. tests/io checks both directions against PCL's own
// reader and writer.

#include "tilam/io/pcd.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <lzf.h>

#include "pcd_codec.h"
#include "text.h"
#include "tilam/io/atomic_file.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "binary PCD data is read and written little-endian");

namespace tilam {

using io_detail::at;
using io_detail::quoted;

namespace {

bool supportedType(char type, std::uint64_t size) {
  if (type == 'F') return size == 4 || size == 8;
  if (type == 'I' || type == 'U') return size == 1 || size == 2 || size == 4 || size == 8;
  return false;
}

// a * b, false on overflow.
bool checkedMul(std::uint64_t a, std::uint64_t b, std::uint64_t& out) { return !__builtin_mul_overflow(a, b, &out); }
bool checkedAdd(std::uint64_t a, std::uint64_t b, std::uint64_t& out) { return !__builtin_add_overflow(a, b, &out); }

std::uint32_t readU32(const char* p) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

// One binary element as a double.
double decodeElement(const char* p, const PcdField& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'I':
      switch (f.size) {
        case 1: {
          std::int8_t v;
          std::memcpy(&v, p, 1);
          return v;
        }
        case 2: {
          std::int16_t v;
          std::memcpy(&v, p, 2);
          return v;
        }
        case 4: {
          std::int32_t v;
          std::memcpy(&v, p, 4);
          return v;
        }
        default: {
          std::int64_t v;
          std::memcpy(&v, p, 8);
          return static_cast<double>(v);
        }
      }
    default:
      switch (f.size) {
        case 1: {
          std::uint8_t v;
          std::memcpy(&v, p, 1);
          return v;
        }
        case 2: {
          std::uint16_t v;
          std::memcpy(&v, p, 2);
          return v;
        }
        case 4: {
          std::uint32_t v;
          std::memcpy(&v, p, 4);
          return v;
        }
        default: {
          std::uint64_t v;
          std::memcpy(&v, p, 8);
          return static_cast<double>(v);
        }
      }
  }
}

// One ascii token as a double, checked against the field's type; nullopt when it is not a value of it.
std::optional<double> decodeToken(std::string_view token, const PcdField& f) {
  if (f.type == 'F') return io_detail::parseDouble(token);
  const unsigned bits = 8 * f.size;
  if (f.type == 'I') {
    const auto v = io_detail::parseInt64(token);
    if (!v) return std::nullopt;
    if (bits < 64 && (*v < -(std::int64_t{1} << (bits - 1)) || *v >= (std::int64_t{1} << (bits - 1))))
      return std::nullopt;
    return static_cast<double>(*v);
  }
  const auto v = io_detail::parseUint64(token);
  if (!v) return std::nullopt;
  if (bits < 64 && *v >= (std::uint64_t{1} << bits)) return std::nullopt;
  return static_cast<double>(*v);
}

std::string typeName(const PcdField& f) { return std::string(1, f.type) + std::to_string(f.size); }

}  // namespace

std::uint64_t PcdHeader::pointSize() const {
  std::uint64_t total = 0;
  for (const PcdField& f : fields) total += std::uint64_t{f.size} * f.count;
  return total;
}

std::optional<std::size_t> PcdHeader::findField(std::string_view name) const {
  for (std::size_t i = 0; i < fields.size(); ++i)
    if (fields[i].name == name) return i;
  return std::nullopt;
}

Result<PcdHeader> parsePcdHeader(std::string_view bytes, std::string_view source) {
  const std::string src(source);
  PcdHeader h;
  std::vector<std::string_view> names;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  std::size_t version_line = 0, fields_line = 0, size_line = 0, type_line = 0, count_line = 0, width_line = 0,
              height_line = 0, viewpoint_line = 0, points_line = 0;
  bool have_data = false;

  io_detail::LineReader reader(bytes);
  std::string_view line;
  while (!have_data && reader.next(line)) {
    const std::vector<std::string_view> tokens = io_detail::splitWhitespace(line);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const std::string_view key = tokens[0];
    const std::size_t n = reader.lineNumber();
    const std::string here = at(source, n);
    const auto once = [&](std::size_t& seen) -> Status {
      if (seen != 0) return Error(here + std::string(key) + " given twice (also on line " + std::to_string(seen) + ")");
      seen = n;
      return Status::ok();
    };
    const auto values = [&](std::size_t count_expected) -> Status {
      if (tokens.size() - 1 != count_expected)
        return Error(here + std::string(key) + " needs " + std::to_string(count_expected) + " value(s), found " +
                     std::to_string(tokens.size() - 1));
      return Status::ok();
    };
    const auto unsignedValue = [&](std::size_t i, std::uint64_t& out) -> Status {
      const auto v = io_detail::parseUint64(tokens[i]);
      if (!v) return Error(here + std::string(key) + ": expected a non-negative integer, found " + quoted(tokens[i]));
      out = *v;
      return Status::ok();
    };

    if (key == "VERSION") {
      TILAM_RETURN_IF_ERROR(once(version_line));
    } else if (key == "FIELDS" || key == "COLUMNS") {
      TILAM_RETURN_IF_ERROR(once(fields_line));
      if (tokens.size() < 2) return Error(here + "FIELDS lists no fields");
      names.assign(tokens.begin() + 1, tokens.end());
    } else if (key == "SIZE" || key == "COUNT") {
      const bool is_size = key == "SIZE";
      TILAM_RETURN_IF_ERROR(once(is_size ? size_line : count_line));
      std::vector<std::uint64_t>& out = is_size ? sizes : counts;
      out.resize(tokens.size() - 1);
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        TILAM_RETURN_IF_ERROR(unsignedValue(i, out[i - 1]));
        if (!is_size && (out[i - 1] == 0 || out[i - 1] > (1u << 20)))
          return Error(here + "COUNT " + quoted(tokens[i]) + " is not in [1, 1048576]");
      }
    } else if (key == "TYPE") {
      TILAM_RETURN_IF_ERROR(once(type_line));
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        if (tokens[i] != "F" && tokens[i] != "I" && tokens[i] != "U")
          return Error(here + "TYPE: expected F, I or U, found " + quoted(tokens[i]));
        types.push_back(tokens[i][0]);
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::size_t& seen = key == "WIDTH" ? width_line : key == "HEIGHT" ? height_line : points_line;
      TILAM_RETURN_IF_ERROR(once(seen));
      TILAM_RETURN_IF_ERROR(values(1));
      TILAM_RETURN_IF_ERROR(unsignedValue(1, key == "WIDTH" ? h.width : key == "HEIGHT" ? h.height : h.points));
    } else if (key == "VIEWPOINT") {
      TILAM_RETURN_IF_ERROR(once(viewpoint_line));
      TILAM_RETURN_IF_ERROR(values(7));
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        const auto v = io_detail::parseDouble(tokens[i]);
        if (!v || !std::isfinite(*v)) return Error(here + "VIEWPOINT: expected a number, found " + quoted(tokens[i]));
      }
    } else if (key == "DATA") {
      TILAM_RETURN_IF_ERROR(values(1));
      if (tokens[1] == "ascii") {
        h.encoding = PcdEncoding::Ascii;
      } else if (tokens[1] == "binary") {
        h.encoding = PcdEncoding::Binary;
      } else if (tokens[1] == "binary_compressed") {
        h.encoding = PcdEncoding::BinaryCompressed;
      } else {
        return Error(here + "DATA: expected ascii, binary or binary_compressed, found " + quoted(tokens[1]));
      }
      h.data_offset = reader.offset();
      h.data_line = n;
      have_data = true;
    } else {
      return Error(here + "unknown PCD header key " + quoted(key) +
                   " (expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA)");
    }
  }

  if (!have_data)
    return Error(src + ": not a PCD file or truncated header: no DATA line in " + std::to_string(reader.lineNumber()) +
                 " line(s)");
  const struct {
    std::size_t line;
    const char* key;
  } required[] = {{fields_line, "FIELDS"}, {size_line, "SIZE"},     {type_line, "TYPE"},
                  {width_line, "WIDTH"},   {height_line, "HEIGHT"}, {points_line, "POINTS"}};
  for (const auto& r : required)
    if (r.line == 0) return Error(src + ": the PCD header has no " + r.key + " line");

  const auto sameLength = [&](std::size_t length, std::size_t line_no, const char* key) -> Status {
    if (length != names.size())
      return Error(at(source, line_no) + key + " has " + std::to_string(length) + " value(s), FIELDS (line " +
                   std::to_string(fields_line) + ") has " + std::to_string(names.size()));
    return Status::ok();
  };
  TILAM_RETURN_IF_ERROR(sameLength(sizes.size(), size_line, "SIZE"));
  TILAM_RETURN_IF_ERROR(sameLength(types.size(), type_line, "TYPE"));
  if (count_line != 0) {
    TILAM_RETURN_IF_ERROR(sameLength(counts.size(), count_line, "COUNT"));
  } else {
    counts.assign(names.size(), 1);
  }

  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!supportedType(types[i], sizes[i]))
      return Error(at(source, type_line) + "field '" + std::string(names[i]) + "': TYPE " + types[i] + " with SIZE " +
                   std::to_string(sizes[i]) + " is not supported (F: 4 or 8; I, U: 1, 2, 4 or 8)");
    for (std::size_t j = 0; j < i; ++j)
      if (names[i] != "_" && names[i] == names[j])
        return Error(at(source, fields_line) + "field '" + std::string(names[i]) + "' listed twice");
    h.fields.push_back(PcdField{std::string(names[i]), static_cast<std::uint32_t>(sizes[i]), types[i],
                                static_cast<std::uint32_t>(counts[i])});
  }

  std::uint64_t wh = 0;
  const bool wh_fits = checkedMul(h.width, h.height, wh);
  if (!wh_fits || wh != h.points)
    return Error(at(source, points_line) + "POINTS " + std::to_string(h.points) + " but WIDTH " +
                 std::to_string(h.width) + " x HEIGHT " + std::to_string(h.height) +
                 (wh_fits ? " = " + std::to_string(wh) : std::string(" overflows")));

  const std::uint64_t total = bytes.size();
  const std::uint64_t after_header = total - h.data_offset;
  const auto truncated = [&](const std::string& what, std::uint64_t need, std::uint64_t at_byte) {
    return Error(src + ": truncated: " + what + " needs " + std::to_string(need) + " bytes after the header at byte " +
                 std::to_string(at_byte) + ", the file has " + std::to_string(total) + " bytes");
  };
  if (h.encoding == PcdEncoding::Binary) {
    std::uint64_t need = 0;
    if (!checkedMul(h.points, h.pointSize(), need))
      return Error(at(source, points_line) + "POINTS x point size overflows");
    if (after_header < need) return truncated("binary data", need, h.data_offset);
  } else if (h.encoding == PcdEncoding::BinaryCompressed) {
    if (after_header < 8) return truncated("binary_compressed data (two size words)", 8, h.data_offset);
    const std::uint64_t compressed = readU32(bytes.data() + h.data_offset);
    const std::uint64_t uncompressed = readU32(bytes.data() + h.data_offset + 4);
    std::uint64_t packed_point = 0, expected = 0;
    for (const PcdField& f : h.fields)
      if (f.name != "_") packed_point += std::uint64_t{f.size} * f.count;
    if (!checkedMul(h.points, packed_point, expected) || uncompressed != expected)
      return Error(src + ": byte " + std::to_string(h.data_offset + 4) + ": binary_compressed data says " +
                   std::to_string(uncompressed) + " uncompressed bytes, POINTS " + std::to_string(h.points) + " x " +
                   std::to_string(packed_point) + " bytes per point needs " + std::to_string(expected));
    std::uint64_t need = 0;
    checkedAdd(compressed, 8, need);
    if (after_header < need) return truncated("binary_compressed data", need, h.data_offset);
    // LZF expands at most 88-fold (a 3-byte back reference copies 264 bytes): refuse to allocate more.
    if (uncompressed > 88 * compressed)
      return Error(src + ": byte " + std::to_string(h.data_offset) + ": corrupt binary_compressed data: " +
                   std::to_string(compressed) + " LZF bytes cannot expand to " + std::to_string(uncompressed));
  }
  return h;
}

// ---------------------------------------------------------------------------------------------------------
// Decoding

namespace io_detail {

namespace {

Status decodeAscii(std::string_view bytes, std::string_view source, const PcdHeader& h, PcdColumns& out) {
  // The value index (within a line) of each field, and which field each value belongs to.
  std::vector<std::size_t> field_of_value;
  std::vector<std::size_t> first_value(h.fields.size());
  for (std::size_t f = 0; f < h.fields.size(); ++f) {
    first_value[f] = field_of_value.size();
    field_of_value.insert(field_of_value.end(), h.fields[f].count, f);
  }
  // A point line has at least two bytes per value (one character and a separator), so a POINTS that the data
  // cannot hold (a corrupt header, "POINTS 1000000000" over a few lines) must not size the columns.
  const std::uint64_t max_points = (bytes.size() - h.data_offset) / (2 * field_of_value.size()) + 1;
  for (auto& column : out.values) column.reserve(static_cast<std::size_t>(std::min(h.points, max_points)));
  io_detail::LineReader reader(bytes, h.data_offset);
  reader.setLineNumber(h.data_line);
  std::string_view line;
  std::uint64_t point = 0;
  std::vector<double> row(field_of_value.size());
  while (reader.next(line)) {
    const std::vector<std::string_view> tokens = io_detail::splitWhitespace(line);
    if (tokens.empty()) continue;
    const std::string here = at(source, reader.lineNumber());
    if (point == h.points) return Error(here + "more data lines than POINTS (" + std::to_string(h.points) + ")");
    if (tokens.size() != field_of_value.size())
      return Error(here + "point " + std::to_string(point) + ": expected " + std::to_string(field_of_value.size()) +
                   " values, found " + std::to_string(tokens.size()));
    for (std::size_t v = 0; v < tokens.size(); ++v) {
      const PcdField& f = h.fields[field_of_value[v]];
      const auto value = decodeToken(tokens[v], f);
      if (!value)
        return Error(here + "point " + std::to_string(point) + ": field '" + f.name + "': expected a value of type " +
                     typeName(f) + ", found " + quoted(tokens[v]));
      row[v] = *value;
    }
    for (std::size_t k = 0; k < out.fields.size(); ++k) out.values[k].push_back(row[first_value[out.fields[k]]]);
    out.ascii_lines.push_back(reader.lineNumber());
    ++point;
  }
  if (point != h.points)
    return Error(std::string(source) + ": truncated: ascii data has " + std::to_string(point) +
                 " point line(s) after the header (line " + std::to_string(h.data_line) + "), POINTS says " +
                 std::to_string(h.points));
  return Status::ok();
}

void decodeBinary(const char* data, const PcdHeader& h, bool compressed, PcdColumns& out) {
  // binary: points one after the other, fields at their offsets within the point (padding included).
  // binary_compressed (after LZF): field by field, each the values of all points; padding "_" left out.
  std::vector<std::uint64_t> offset(h.fields.size());
  std::uint64_t running = 0;
  for (std::size_t f = 0; f < h.fields.size(); ++f) {
    const std::uint64_t bytes = std::uint64_t{h.fields[f].size} * h.fields[f].count;
    if (compressed && h.fields[f].name == "_") continue;
    offset[f] = running;
    running += compressed ? bytes * h.points : bytes;
  }
  const std::uint64_t point_size = h.pointSize();
  for (std::size_t k = 0; k < out.fields.size(); ++k) {
    const std::size_t field = out.fields[k];
    const PcdField& f = h.fields[field];
    std::vector<double>& column = out.values[k];
    column.resize(h.points);
    for (std::uint64_t i = 0; i < h.points; ++i) {
      const std::uint64_t at_byte = compressed ? offset[field] + i * f.size : i * point_size + offset[field];
      column[i] = decodeElement(data + at_byte, f);
    }
  }
}

}  // namespace

Result<PcdColumns> decodePcdColumns(std::string_view bytes, std::string_view source, const PcdHeader& h,
                                    std::vector<std::size_t> fields) {
  for (const std::size_t f : fields)
    if (f >= h.fields.size() || h.fields[f].count != 1)
      throw std::invalid_argument("decodePcdColumns: field index out of range or COUNT != 1");
  PcdColumns columns;
  columns.fields = std::move(fields);
  columns.values.resize(columns.fields.size());
  if (h.encoding == PcdEncoding::Ascii) {
    TILAM_RETURN_IF_ERROR(decodeAscii(bytes, source, h, columns));
  } else if (h.encoding == PcdEncoding::Binary) {
    decodeBinary(bytes.data() + h.data_offset, h, false, columns);
  } else {
    const std::uint32_t compressed_size = readU32(bytes.data() + h.data_offset);
    const std::uint32_t uncompressed_size = readU32(bytes.data() + h.data_offset + 4);
    std::vector<char> decompressed(uncompressed_size);
    // lzf_decompress reads one byte even for empty input: only call it when there is something to expand.
    const unsigned got = compressed_size == 0 ? 0u
                                              : lzf_decompress(bytes.data() + h.data_offset + 8, compressed_size,
                                                               decompressed.data(), uncompressed_size);
    if (got != uncompressed_size)
      return Error(std::string(source) + ": byte " + std::to_string(h.data_offset + 8) +
                   ": corrupt binary_compressed data: " + std::to_string(compressed_size) +
                   " LZF bytes do not expand to " + std::to_string(uncompressed_size) + " bytes");
    decodeBinary(decompressed.data(), h, true, columns);
  }
  return columns;
}

std::string pcdPlace(std::string_view source, const PcdHeader& h, const PcdColumns& columns, std::uint64_t i,
                     std::size_t field) {
  const std::string point = "point " + std::to_string(i) + ": ";
  switch (h.encoding) {
    case PcdEncoding::Ascii:
      return at(source, columns.ascii_lines[static_cast<std::size_t>(i)]) + point;
    case PcdEncoding::Binary: {
      std::uint64_t offset = 0;
      for (std::size_t f = 0; f < field; ++f) offset += std::uint64_t{h.fields[f].size} * h.fields[f].count;
      return std::string(source) + ": byte " + std::to_string(h.data_offset + i * h.pointSize() + offset) + ": " +
             point;
    }
    case PcdEncoding::BinaryCompressed:
      break;
  }
  return std::string(source) + ": binary_compressed " + point;
}

}  // namespace io_detail

namespace {

// The fields of a scan PCD that the reader uses, by role.
enum Role { kX, kY, kZ, kIntensity, kRange, kBeam, kTurntable, kLine, kLabel, kNumRoles };
constexpr const char* kRoleNames[kNumRoles] = {"x",    "y",         "z",    "intensity",  "range",
                                               "beam", "turntable", "line", "true_ground"};

}  // namespace

Result<Scan> parseScanPcd(std::string_view bytes, std::string_view source, ScanAngleConvention convention) {
  auto header = parsePcdHeader(bytes, source);
  if (!header) return header.error();
  const PcdHeader& h = *header;
  const std::string src(source);

  std::optional<std::size_t> role_field[kNumRoles];
  for (int r = 0; r < kNumRoles; ++r) {
    role_field[r] = h.findField(kRoleNames[r]);
    if (!role_field[r]) continue;
    const PcdField& f = h.fields[*role_field[r]];
    if (f.count != 1)
      return Error(src + ": field '" + f.name + "' has COUNT " + std::to_string(f.count) + ", expected 1");
    if ((r == kLine || r == kLabel) && f.type == 'F')
      return Error(src + ": field '" + f.name + "' has TYPE F, expected an integer type (I or U)");
  }
  for (int r : {kX, kY, kZ})
    if (!role_field[r]) {
      std::string listed;
      for (const PcdField& f : h.fields) listed += " " + f.name;
      return Error(src + ": no field '" + kRoleNames[r] + "' (FIELDS:" + listed + "); a scan needs x y z");
    }
  const int raw_fields = !!role_field[kRange] + !!role_field[kBeam] + !!role_field[kTurntable];
  if (raw_fields != 0 && (raw_fields != 3 || !role_field[kLine]))
    return Error(src + ": raw measurements need all of the fields range, beam, turntable and line; found" +
                 (role_field[kRange] ? " range" : "") + (role_field[kBeam] ? " beam" : "") +
                 (role_field[kTurntable] ? " turntable" : "") + (role_field[kLine] ? " line" : ""));
  const bool has_raw = raw_fields == 3;

  // The column of each present role in the decoded columns.
  std::vector<std::size_t> wanted;
  std::size_t column_of[kNumRoles] = {};
  for (int r = 0; r < kNumRoles; ++r) {
    if (!role_field[r]) continue;
    column_of[r] = wanted.size();
    wanted.push_back(*role_field[r]);
  }
  auto decoded = io_detail::decodePcdColumns(bytes, source, h, std::move(wanted));
  if (!decoded) return decoded.error();
  const io_detail::PcdColumns& columns = *decoded;
  const auto value = [&](std::size_t i, int r) { return columns.values[column_of[r]][i]; };
  const auto where = [&](std::size_t i, int r) { return io_detail::pcdPlace(source, h, columns, i, *role_field[r]); };

  const std::size_t n = static_cast<std::size_t>(h.points);
  Scan scan;
  PointCloud& cloud = scan.cloud_L;
  cloud.points.resize(n);
  if (role_field[kIntensity]) cloud.intensity.resize(n);
  if (role_field[kLine]) cloud.line.resize(n);
  if (role_field[kLabel]) cloud.label.resize(n);
  scan.raw.convention = convention;
  if (has_raw) scan.raw.measurements.resize(n);

  const auto finiteValue = [&](std::size_t i, int r, double& out) -> Status {
    out = value(i, r);
    if (!std::isfinite(out))
      return Error(where(i, r) + kRoleNames[r] + " is " + std::to_string(out) +
                   "; session scans must not contain non-finite values");
    return Status::ok();
  };
  const auto floatValue = [&](std::size_t i, int r, float& out) -> Status {
    double v = 0.0;
    TILAM_RETURN_IF_ERROR(finiteValue(i, r, v));
    out = static_cast<float>(v);
    if (!std::isfinite(out))
      return Error(where(i, r) + kRoleNames[r] + " " + std::to_string(v) + " does not fit a float");
    return Status::ok();
  };

  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d& p = cloud.points[i];
    TILAM_RETURN_IF_ERROR(finiteValue(i, kX, p.x()));
    TILAM_RETURN_IF_ERROR(finiteValue(i, kY, p.y()));
    TILAM_RETURN_IF_ERROR(finiteValue(i, kZ, p.z()));
    float intensity = 0.0f;
    if (role_field[kIntensity]) {
      TILAM_RETURN_IF_ERROR(floatValue(i, kIntensity, intensity));
      cloud.intensity[i] = intensity;
    }
    std::int32_t line = 0;
    if (role_field[kLine]) {
      const double v = value(i, kLine);
      if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max())
        return Error(where(i, kLine) + "line " + std::to_string(v) + " does not fit a 32-bit integer");
      line = static_cast<std::int32_t>(v);
      cloud.line[i] = line;
    }
    if (role_field[kLabel]) {
      const double v = value(i, kLabel);
      if (v == 1.0) {
        cloud.label[i] = PointLabel::Ground;
      } else if (v == 0.0) {
        cloud.label[i] = PointLabel::NonGround;
      } else if (v == 255.0 || v == -1.0) {
        cloud.label[i] = PointLabel::Unknown;
      } else {
        return Error(where(i, kLabel) + "true_ground is " + std::to_string(static_cast<long long>(v)) +
                     ", expected 1 (ground), 0 (not ground) or 255 (unknown)");
      }
    }
    if (has_raw) {
      RawMeasurement& m = scan.raw.measurements[i];
      TILAM_RETURN_IF_ERROR(finiteValue(i, kRange, m.range_m));
      TILAM_RETURN_IF_ERROR(finiteValue(i, kBeam, m.beam_rad));
      TILAM_RETURN_IF_ERROR(finiteValue(i, kTurntable, m.turntable_rad));
      m.intensity = intensity;
      m.line = line;
    }
  }
  return scan;
}

// ---------------------------------------------------------------------------------------------------------
// Encoding

std::size_t scanPointCount(const Scan& scan) {
  return scan.cloud_L.empty() ? scan.raw.measurements.size() : scan.cloud_L.size();
}

Result<std::string> io_detail::encodePcd(const PointCloud& cloud, const std::vector<RawMeasurement>& raw,
                                         PcdCoordinates coordinates, const char* label_field) {
  if (auto s = cloud.validate(); !s) return s.error().withContext("scan");
  const std::size_t n = cloud.size();
  const bool with_raw = !raw.empty();
  if (with_raw && raw.size() != n)
    return Error("scan: " + std::to_string(raw.size()) + " raw measurements for " + std::to_string(n) +
                 " points; the PCD stores one raw measurement per point");
  const bool with_intensity = cloud.hasIntensity() || with_raw;
  const bool with_line = cloud.hasLine() || with_raw;
  const bool with_label = cloud.hasLabel();
  const std::size_t xyz_size = coordinates == PcdCoordinates::Double ? 8 : 4;

  std::string fields, sizes, types, counts;
  std::size_t point_size = 0;
  const auto add = [&](const char* name, std::size_t size, char type) {
    const char* separator = fields.empty() ? "" : " ";
    fields += separator + std::string(name);
    sizes += separator + std::to_string(size);
    types += separator + std::string(1, type);
    counts += separator + std::string("1");
    point_size += size;
  };
  for (const char* name : {"x", "y", "z"}) add(name, xyz_size, 'F');
  if (with_intensity) add("intensity", 4, 'F');
  if (with_raw) {
    for (const char* name : {"range", "beam", "turntable"}) add(name, 4, 'F');
  }
  if (with_line) add("line", 4, 'I');
  if (with_label) add(label_field, 1, 'U');

  std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes +
                    "\nTYPE " + types + "\nCOUNT " + counts + "\nWIDTH " + std::to_string(n) +
                    "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA binary\n";
  const std::size_t header_size = out.size();
  out.resize(header_size + n * point_size);
  char* p = out.data() + header_size;

  const auto putFloat = [&](std::size_t i, const char* name, double value) -> Status {
    const float f = static_cast<float>(value);
    if (!std::isfinite(f))
      return Error("scan: point " + std::to_string(i) + ": " + name + " " + std::to_string(value) +
                   " is not a finite 32-bit float");
    std::memcpy(p, &f, 4);
    p += 4;
    return Status::ok();
  };
  const auto putCoordinate = [&](std::size_t i, const char* name, double value) -> Status {
    if (coordinates == PcdCoordinates::Float) return putFloat(i, name, value);
    std::memcpy(p, &value, 8);  // finite: checked by validate()
    p += 8;
    return Status::ok();
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& q = cloud.points[i];
    TILAM_RETURN_IF_ERROR(putCoordinate(i, "x", q.x()));
    TILAM_RETURN_IF_ERROR(putCoordinate(i, "y", q.y()));
    TILAM_RETURN_IF_ERROR(putCoordinate(i, "z", q.z()));
    if (with_intensity) {
      const bool both = cloud.hasIntensity() && with_raw;
      if (both && !(cloud.intensity[i] == raw[i].intensity))
        return Error("scan: point " + std::to_string(i) + ": cloud intensity " + std::to_string(cloud.intensity[i]) +
                     " differs from raw intensity " + std::to_string(raw[i].intensity) +
                     "; the PCD stores one intensity");
      TILAM_RETURN_IF_ERROR(putFloat(i, "intensity", cloud.hasIntensity() ? cloud.intensity[i] : raw[i].intensity));
    }
    if (with_raw) {
      TILAM_RETURN_IF_ERROR(putFloat(i, "range", raw[i].range_m));
      TILAM_RETURN_IF_ERROR(putFloat(i, "beam", raw[i].beam_rad));
      TILAM_RETURN_IF_ERROR(putFloat(i, "turntable", raw[i].turntable_rad));
    }
    if (with_line) {
      if (cloud.hasLine() && with_raw && cloud.line[i] != raw[i].line)
        return Error("scan: point " + std::to_string(i) + ": cloud line " + std::to_string(cloud.line[i]) +
                     " differs from raw line " + std::to_string(raw[i].line) + "; the PCD stores one line");
      const std::int32_t line = cloud.hasLine() ? cloud.line[i] : raw[i].line;
      std::memcpy(p, &line, 4);
      p += 4;
    }
    if (with_label) {
      std::uint8_t byte = 0;
      switch (cloud.label[i]) {
        case PointLabel::Ground:
          byte = 1;
          break;
        case PointLabel::NonGround:
          byte = 0;
          break;
        case PointLabel::Unknown:
          byte = 255;
          break;
        default:
          return Error("scan: point " + std::to_string(i) + ": label " +
                       std::to_string(static_cast<int>(cloud.label[i])) + " is not a PointLabel");
      }
      *p++ = static_cast<char>(byte);
    }
  }
  return out;
}

Result<std::string> encodeScanPcd(const Scan& scan) {
  if (scan.cloud_L.empty() && !scan.raw.measurements.empty())
    return io_detail::encodePcd(laserPointsFromRaw(scan.raw), scan.raw.measurements, io_detail::PcdCoordinates::Float);
  return io_detail::encodePcd(scan.cloud_L, scan.raw.measurements, io_detail::PcdCoordinates::Float);
}

Status writeScanPcd(const std::filesystem::path& path, const Scan& scan) {
  auto bytes = encodeScanPcd(scan);
  if (!bytes) return bytes.error().withContext(path.string());
  return writeFileAtomically(path, *bytes);
}

Result<Scan> readScanPcd(const std::filesystem::path& path, ScanAngleConvention convention) {
  auto bytes = readWholeFile(path);
  if (!bytes) return bytes.error();
  return parseScanPcd(*bytes, path.string(), convention);
}

}  // namespace tilam

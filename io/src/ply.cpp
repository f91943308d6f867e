// PLY vertex reader and binary writer (see cloud_readers.h). Our own strict reader rather than PCL's PLYReader:
// PCL's reader prints through PCL_ERROR/PCL_WARN and accepts files that are short of data, so every size and
// the header are checked here and nothing is printed. tests/io checks both directions against PCL.
//
// Format (Greg Turk's PLY, as written by PCL, CloudCompare, Open3D, MeshLab): "ply", "format <encoding> 1.0",
// "comment"/"obj_info" lines, "element <name> <count>" each followed by its "property <type> <name>" or
// "property list <count type> <item type> <name>" lines, "end_header"; then the elements in header order.
// Ascii data has one element instance per line.

#include <cmath>
#include <cstring>
#include <limits>

#include "cloud_formats.h"
#include "text.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "PLY data is decoded on a little-endian host");

namespace tilam::io_detail {

namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct PlyTypeName {
  const char* name;
  PlyType type;
};
// Both the original names and the sized names of PLY 1.0 as written by newer tools.
constexpr PlyTypeName kTypeNames[] = {
    {"char", PlyType::Int8},       {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
    {"uint8", PlyType::UInt8},     {"short", PlyType::Int16},     {"int16", PlyType::Int16},
    {"ushort", PlyType::UInt16},   {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
    {"int32", PlyType::Int32},     {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
    {"float", PlyType::Float32},   {"float32", PlyType::Float32}, {"double", PlyType::Float64},
    {"float64", PlyType::Float64},
};

std::optional<PlyType> typeFromName(std::string_view name) {
  for (const PlyTypeName& t : kTypeNames)
    if (name == t.name) return t.type;
  return std::nullopt;
}

std::size_t typeSize(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 0;
}

bool isInteger(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;  // the item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::size_t line = 0;  // of the "element" line
  std::vector<PlyProperty> properties;

  bool hasList() const {
    for (const PlyProperty& p : properties)
      if (p.is_list) return true;
    return false;
  }
  std::uint64_t scalarSize() const {  // bytes of one instance without lists
    std::uint64_t s = 0;
    for (const PlyProperty& p : properties) s += typeSize(p.type);
    return s;
  }
};

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;  // byte just after the end_header line
  std::size_t data_line = 0;    // line of end_header
};

bool equalsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

Result<PlyHeader> parsePlyHeader(std::string_view bytes, std::string_view source) {
  const std::string src(source);
  LineReader reader(bytes);
  std::string_view line;
  if (!reader.next(line)) return Error(src + ": empty file, expected a PLY header starting with 'ply'");
  if (line != "ply") return Error(at(source, 1) + "not a PLY file: expected 'ply', found " + quoted(line));

  PlyHeader h;
  bool have_format = false;
  while (reader.next(line)) {
    const std::vector<std::string_view> t = splitWhitespace(line);
    const std::string here = at(source, reader.lineNumber());
    if (t.empty()) return Error(here + "empty line in the PLY header");
    const std::string_view key = t[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      if (t.size() != 1) return Error(here + "expected 'end_header' alone, found " + quoted(line));
      if (!have_format) return Error(here + "end_header before the 'format' line");
      h.data_offset = reader.offset();
      h.data_line = reader.lineNumber();
      return h;
    }
    if (key == "format") {
      if (have_format) return Error(here + "'format' given twice");
      if (t.size() != 3 || t[2] != "1.0")
        return Error(here + "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0', found " +
                     quoted(line));
      if (t[1] == "ascii") {
        h.encoding = PlyEncoding::Ascii;
      } else if (t[1] == "binary_little_endian") {
        h.encoding = PlyEncoding::BinaryLittleEndian;
      } else if (t[1] == "binary_big_endian") {
        h.encoding = PlyEncoding::BinaryBigEndian;
      } else {
        return Error(here + "format: expected ascii, binary_little_endian or binary_big_endian, found " + quoted(t[1]));
      }
      have_format = true;
    } else if (key == "element") {
      if (!have_format) return Error(here + "'element' before the 'format' line");
      if (t.size() != 3) return Error(here + "expected 'element <name> <count>', found " + quoted(line));
      const auto count = parseUint64(t[2]);
      if (!count) return Error(here + "element " + quoted(t[1]) + ": expected a count, found " + quoted(t[2]));
      for (const PlyElement& e : h.elements)
        if (e.name == t[1])
          return Error(here + "element " + quoted(t[1]) + " declared twice (also on line " + std::to_string(e.line) +
                       ")");
      h.elements.push_back(PlyElement{std::string(t[1]), *count, reader.lineNumber(), {}});
    } else if (key == "property") {
      if (h.elements.empty()) return Error(here + "'property' before any 'element'");
      PlyProperty p;
      if (t.size() == 3) {
        const auto type = typeFromName(t[1]);
        if (!type) return Error(here + "property " + quoted(t[2]) + ": unknown type " + quoted(t[1]));
        p.type = *type;
        p.name = std::string(t[2]);
      } else if (t.size() == 5 && t[1] == "list") {
        const auto count_type = typeFromName(t[2]);
        const auto item_type = typeFromName(t[3]);
        if (!count_type || !isInteger(*count_type))
          return Error(here + "property list " + quoted(t[4]) + ": expected an integer count type, found " +
                       quoted(t[2]));
        if (!item_type) return Error(here + "property list " + quoted(t[4]) + ": unknown item type " + quoted(t[3]));
        p.is_list = true;
        p.count_type = *count_type;
        p.type = *item_type;
        p.name = std::string(t[4]);
      } else {
        return Error(here +
                     "expected 'property <type> <name>' or 'property list <count type> <item type> <name>', "
                     "found " +
                     quoted(line));
      }
      PlyElement& e = h.elements.back();
      for (const PlyProperty& q : e.properties)
        if (q.name == p.name) return Error(here + "element '" + e.name + "': property '" + p.name + "' listed twice");
      e.properties.push_back(std::move(p));
    } else {
      return Error(here + "unknown PLY header keyword " + quoted(key) +
                   " (expected format, comment, obj_info, element, property or end_header)");
    }
  }
  return Error(src + ": not a PLY file or truncated header: no end_header line in " +
               std::to_string(reader.lineNumber()) + " line(s)");
}

// One binary value as a double; `swap` for big-endian data.
double readBinary(const char* p, PlyType t, bool swap) {
  char b[8];
  const std::size_t n = typeSize(t);
  std::memcpy(b, p, n);
  if (swap) std::reverse(b, b + n);
  switch (t) {
    case PlyType::Int8: {
      std::int8_t v;
      std::memcpy(&v, b, 1);
      return v;
    }
    case PlyType::UInt8: {
      std::uint8_t v;
      std::memcpy(&v, b, 1);
      return v;
    }
    case PlyType::Int16: {
      std::int16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::UInt16: {
      std::uint16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::Int32: {
      std::int32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::UInt32: {
      std::uint32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::Float32: {
      float v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::Float64: {
      double v;
      std::memcpy(&v, b, 8);
      return v;
    }
  }
  return 0.0;
}

// One ascii value of type t; nullopt when the token is not a value of it.
std::optional<double> parseAscii(std::string_view token, PlyType t) {
  if (!isInteger(t)) return parseDouble(token);
  const auto v = parseInt64(token);
  if (!v) return std::nullopt;
  std::int64_t lo = 0, hi = 0;
  switch (t) {
    case PlyType::Int8:
      lo = -128, hi = 127;
      break;
    case PlyType::UInt8:
      lo = 0, hi = 255;
      break;
    case PlyType::Int16:
      lo = -32768, hi = 32767;
      break;
    case PlyType::UInt16:
      lo = 0, hi = 65535;
      break;
    case PlyType::Int32:
      lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
      break;
    default:
      lo = 0, hi = std::numeric_limits<std::uint32_t>::max();
      break;
  }
  if (*v < lo || *v > hi) return std::nullopt;
  return static_cast<double>(*v);
}

const char* typeLabel(PlyType t) {
  for (const PlyTypeName& n : kTypeNames)
    if (n.type == t) return n.name;  // the first (original) name
  return "?";
}

// The properties of the vertex element that the reader uses.
struct VertexRoles {
  std::size_t xyz[3] = {};
  std::optional<std::size_t> intensity;
};

// Builds the cloud from the decoded x y z (intensity) of vertex i.
// `place` is called for an error message only.
template <class Place>
Status addVertex(const double* v, bool with_intensity, const CloudReadOptions& options, LoadedCloud& out,
                 const Place& place) {
  const Eigen::Vector3d p(v[0], v[1], v[2]);
  const float intensity = static_cast<float>(v[3]);
  if (with_intensity && std::isfinite(v[3]) && !std::isfinite(intensity))
    return Error(place() + "intensity " + std::to_string(v[3]) + " does not fit a float");
  auto keep = keepFinite(p, with_intensity ? &intensity : nullptr, options, out, place);
  if (!keep) return keep.error();
  if (*keep) {
    out.cloud.points.push_back(p);
    if (with_intensity) out.cloud.intensity.push_back(intensity);
  }
  return Status::ok();
}

Status readAsciiVertices(std::string_view bytes, std::string_view source, const PlyHeader& h, std::size_t vertex,
                         const VertexRoles& roles, const CloudReadOptions& options, LoadedCloud& out) {
  LineReader reader(bytes, h.data_offset);
  reader.setLineNumber(h.data_line);
  std::string_view line;
  const auto nextLine = [&]() {
    while (reader.next(line))
      if (!splitWhitespace(line).empty()) return true;
    return false;
  };
  // Elements before the vertex element: one line per instance, not checked further.
  for (std::size_t e = 0; e < vertex; ++e)
    for (std::uint64_t i = 0; i < h.elements[e].count; ++i)
      if (!nextLine())
        return Error(std::string(source) + ": truncated: ascii data ends in element '" + h.elements[e].name +
                     "' (line " + std::to_string(h.elements[e].line) + "), instance " + std::to_string(i) + " of " +
                     std::to_string(h.elements[e].count));
  const PlyElement& ve = h.elements[vertex];
  const bool with_intensity = roles.intensity.has_value();
  double v[4] = {0.0, 0.0, 0.0, 0.0};
  for (std::uint64_t i = 0; i < ve.count; ++i) {
    if (!nextLine())
      return Error(std::string(source) + ": truncated: ascii data has " + std::to_string(i) +
                   " vertex line(s) after the header (line " + std::to_string(h.data_line) +
                   "), element vertex (line " + std::to_string(ve.line) + ") says " + std::to_string(ve.count));
    const std::vector<std::string_view> tokens = splitWhitespace(line);
    const std::string here = at(source, reader.lineNumber()) + "vertex " + std::to_string(i) + ": ";
    std::size_t k = 0;
    for (std::size_t p = 0; p < ve.properties.size(); ++p) {
      const PlyProperty& prop = ve.properties[p];
      if (k >= tokens.size())
        return Error(here + "expected a value for property '" + prop.name + "', found the end of the line");
      if (prop.is_list) {
        const auto n = parseAscii(tokens[k], prop.count_type);
        if (!n || *n < 0)
          return Error(here + "property list '" + prop.name + "': expected a count, found " + quoted(tokens[k]));
        k += 1 + static_cast<std::size_t>(*n);
        if (k > tokens.size())
          return Error(here + "property list '" + prop.name + "': " + std::to_string(static_cast<long long>(*n)) +
                       " items announced, the line ends first");
        continue;
      }
      int slot = -1;
      for (int c = 0; c < 3; ++c)
        if (roles.xyz[c] == p) slot = c;
      if (roles.intensity && *roles.intensity == p) slot = 3;
      if (slot >= 0) {
        const auto value = parseAscii(tokens[k], prop.type);
        if (!value)
          return Error(here + "property '" + prop.name + "': expected a " + typeLabel(prop.type) + ", found " +
                       quoted(tokens[k]));
        v[slot] = *value;
      }
      ++k;
    }
    if (k != tokens.size())
      return Error(here + "expected " + std::to_string(k) + " values, found " + std::to_string(tokens.size()));
    TILAM_RETURN_IF_ERROR(addVertex(v, with_intensity, options, out, [&] { return here; }));
  }
  return Status::ok();
}

// Skips or reads binary element instances; `pos` advances. Every read is bounds-checked.
Status readBinaryData(std::string_view bytes, std::string_view source, const PlyHeader& h, std::size_t vertex,
                      const VertexRoles& roles, const CloudReadOptions& options, LoadedCloud& out) {
  const bool swap = h.encoding == PlyEncoding::BinaryBigEndian;
  const std::uint64_t size = bytes.size();
  std::uint64_t pos = h.data_offset;
  const std::string src(source);
  const auto truncated = [&](const PlyElement& e, std::uint64_t i, std::uint64_t at_byte, std::uint64_t need) {
    return Error(src + ": byte " + std::to_string(at_byte) + ": truncated: element '" + e.name + "' (line " +
                 std::to_string(e.line) + ") instance " + std::to_string(i) + " of " + std::to_string(e.count) +
                 " needs " + std::to_string(need) + " more byte(s), the file has " + std::to_string(size) + " bytes");
  };
  // Walks one instance with lists; returns its end.
  const auto walk = [&](const PlyElement& e, std::uint64_t i, std::uint64_t start,
                        std::uint64_t offsets[]) -> Result<std::uint64_t> {
    std::uint64_t p = start;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& prop = e.properties[k];
      offsets[k] = p;
      if (!prop.is_list) {
        if (size - p < typeSize(prop.type)) return truncated(e, i, p, typeSize(prop.type));
        p += typeSize(prop.type);
        continue;
      }
      if (size - p < typeSize(prop.count_type)) return truncated(e, i, p, typeSize(prop.count_type));
      const double n = readBinary(bytes.data() + p, prop.count_type, swap);
      if (n < 0)
        return Error(src + ": byte " + std::to_string(p) + ": element '" + e.name + "' instance " + std::to_string(i) +
                     ": property list '" + prop.name + "': negative count " +
                     std::to_string(static_cast<long long>(n)));
      p += typeSize(prop.count_type);
      const std::uint64_t items = static_cast<std::uint64_t>(n) * typeSize(prop.type);
      if (size - p < items) return truncated(e, i, p, items);
      p += items;
    }
    return p;
  };

  for (std::size_t e = 0; e < vertex; ++e) {
    const PlyElement& el = h.elements[e];
    if (!el.hasList()) {
      std::uint64_t need = 0;
      if (__builtin_mul_overflow(el.count, el.scalarSize(), &need) || size - pos < need) {
        const std::uint64_t whole = el.scalarSize() == 0 ? 0 : (size - pos) / el.scalarSize();
        return truncated(el, whole, pos + whole * el.scalarSize(), el.scalarSize());
      }
      pos += need;
      continue;
    }
    std::vector<std::uint64_t> offsets(el.properties.size());
    for (std::uint64_t i = 0; i < el.count; ++i) {
      auto end = walk(el, i, pos, offsets.data());
      if (!end) return end.error();
      pos = *end;
    }
  }

  const PlyElement& ve = h.elements[vertex];
  const bool with_intensity = roles.intensity.has_value();
  std::vector<std::uint64_t> offsets(ve.properties.size());
  const bool fixed = !ve.hasList();
  const std::uint64_t stride = ve.scalarSize();
  if (fixed) {
    std::uint64_t need = 0;
    if (__builtin_mul_overflow(ve.count, stride, &need) || size - pos < need) {
      const std::uint64_t whole = (size - pos) / stride;
      return Error(src + ": truncated: vertex data needs " + std::to_string(ve.count) + " x " + std::to_string(stride) +
                   " bytes from byte " + std::to_string(pos) + ", the file has " + std::to_string(size) +
                   " bytes; vertex " + std::to_string(whole) + " at byte " + std::to_string(pos + whole * stride) +
                   " is incomplete");
    }
    std::uint64_t o = 0;
    for (std::size_t k = 0; k < ve.properties.size(); ++k) {
      offsets[k] = o;
      o += typeSize(ve.properties[k].type);
    }
    out.cloud.points.reserve(static_cast<std::size_t>(ve.count));
    if (with_intensity) out.cloud.intensity.reserve(static_cast<std::size_t>(ve.count));
  }
  double v[4] = {0.0, 0.0, 0.0, 0.0};
  for (std::uint64_t i = 0; i < ve.count; ++i) {
    const std::uint64_t start = pos;
    if (fixed) {
      pos += stride;
    } else {
      auto end = walk(ve, i, pos, offsets.data());
      if (!end) return end.error();
      pos = *end;
    }
    const auto at_prop = [&](std::size_t k) { return (fixed ? start + offsets[k] : offsets[k]); };
    for (int c = 0; c < 3; ++c)
      v[c] = readBinary(bytes.data() + at_prop(roles.xyz[c]), ve.properties[roles.xyz[c]].type, swap);
    if (with_intensity)
      v[3] = readBinary(bytes.data() + at_prop(*roles.intensity), ve.properties[*roles.intensity].type, swap);
    TILAM_RETURN_IF_ERROR(addVertex(v, with_intensity, options, out, [&] {
      return src + ": byte " + std::to_string(start) + ": vertex " + std::to_string(i) + ": ";
    }));
  }
  return Status::ok();
}

}  // namespace

Status parsePlyCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                     LoadedCloud& out) {
  auto header = parsePlyHeader(bytes, source);
  if (!header) return header.error();
  const PlyHeader& h = *header;
  const std::string src(source);

  std::optional<std::size_t> vertex;
  for (std::size_t e = 0; e < h.elements.size(); ++e)
    if (h.elements[e].name == "vertex") vertex = e;
  if (!vertex) {
    std::string listed;
    for (const PlyElement& e : h.elements) listed += " " + e.name;
    return Error(src + ": no element 'vertex' (elements:" + (listed.empty() ? std::string(" none") : listed) + ")");
  }
  const PlyElement& ve = h.elements[*vertex];
  VertexRoles roles;
  for (int c = 0; c < 3; ++c) {
    const char* name = c == 0 ? "x" : c == 1 ? "y" : "z";
    bool found = false;
    for (std::size_t k = 0; k < ve.properties.size(); ++k) {
      if (ve.properties[k].name != name) continue;
      if (ve.properties[k].is_list)
        return Error(at(source, ve.line) + "element vertex: property '" + name + "' is a list, expected a scalar");
      roles.xyz[c] = k;
      found = true;
    }
    if (!found) return Error(at(source, ve.line) + "element vertex has no property '" + name + "'");
  }
  for (std::size_t k = 0; k < ve.properties.size() && !roles.intensity; ++k)
    if (!ve.properties[k].is_list &&
        (equalsNoCase(ve.properties[k].name, "intensity") || equalsNoCase(ve.properties[k].name, "scalar_intensity")))
      roles.intensity = k;

  out.num_records = static_cast<std::size_t>(ve.count);
  if (h.encoding == PlyEncoding::Ascii) return readAsciiVertices(bytes, source, h, *vertex, roles, options, out);
  return readBinaryData(bytes, source, h, *vertex, roles, options, out);
}

std::string encodePly(const PointCloud& cloud, bool double_xyz) {
  const bool with_intensity = cloud.hasIntensity();
  const char* xyz_type = double_xyz ? "double" : "float";
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment TILAM point cloud\nelement vertex " +
                    std::to_string(cloud.size()) + "\n";
  for (const char* name : {"x", "y", "z"}) out += std::string("property ") + xyz_type + " " + name + "\n";
  if (with_intensity) out += "property float intensity\n";
  out += "end_header\n";
  const std::size_t xyz_size = double_xyz ? 8 : 4;
  const std::size_t stride = 3 * xyz_size + (with_intensity ? 4 : 0);
  const std::size_t header_size = out.size();
  out.resize(header_size + cloud.size() * stride);
  char* p = out.data() + header_size;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const double value = cloud.points[i][c];
      if (double_xyz) {
        std::memcpy(p, &value, 8);
      } else {
        const float f = static_cast<float>(value);
        std::memcpy(p, &f, 4);
      }
      p += xyz_size;
    }
    if (with_intensity) {
      std::memcpy(p, &cloud.intensity[i], 4);
      p += 4;
    }
  }
  return out;
}

}  // namespace tilam::io_detail

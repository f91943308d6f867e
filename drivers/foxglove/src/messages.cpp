#include "tilam/foxglove/messages.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "foxglove/FrameTransform.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/PosesInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace tilam::foxglove {
namespace {

namespace fg = ::foxglove;
using Numeric = fg::PackedElementField::NumericType;

constexpr std::uint64_t kNsPerS = 1'000'000'000ULL;
constexpr std::uint16_t kNoLine16 = std::numeric_limits<std::uint16_t>::max();
constexpr std::uint32_t kNoLine32 = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint8_t kGround = 1;
constexpr std::uint8_t kNonGround = 0;
constexpr std::uint8_t kUnknownGround = 255;

// ---- encoding helpers ----

void setTimestamp(std::uint64_t t_ns, google::protobuf::Timestamp* ts) {
  ts->set_seconds(static_cast<std::int64_t>(t_ns / kNsPerS));
  ts->set_nanos(static_cast<std::int32_t>(t_ns % kNsPerS));
}

void setPose(const Eigen::Isometry3d& T, fg::Pose* pose) {
  const Eigen::Vector3d& t = T.translation();
  pose->mutable_position()->set_x(t.x());
  pose->mutable_position()->set_y(t.y());
  pose->mutable_position()->set_z(t.z());
  const Eigen::Quaterniond q = Eigen::Quaterniond(T.linear()).normalized();
  pose->mutable_orientation()->set_x(q.x());
  pose->mutable_orientation()->set_y(q.y());
  pose->mutable_orientation()->set_z(q.z());
  pose->mutable_orientation()->set_w(q.w());
}

// The coordinate origin of a point set: the bounding-box centre, floored to whole metres, so that FLOAT32
// offsets from it stay small (see messages.h).
Eigen::Vector3d originOf(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = points.front();
  Eigen::Vector3d hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (0.5 * (lo + hi)).array().floor().matrix();
}

template <class U>
void putLittleEndian(U bits, unsigned char* out) {
  for (std::size_t i = 0; i < sizeof(U); ++i) out[i] = static_cast<unsigned char>((bits >> (8 * i)) & 0xFFu);
}

void putFloat32(float v, unsigned char* out) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  putLittleEndian(bits, out);
}

void addField(fg::PointCloud& msg, const char* name, std::uint32_t offset, Numeric type) {
  fg::PackedElementField* f = msg.add_fields();
  f->set_name(name);
  f->set_offset(offset);
  f->set_type(type);
}

// ---- decoding helpers ----

template <class Msg>
Status parse(std::string_view bytes, Msg& msg, const std::string& what) {
  if (bytes.size() > static_cast<std::size_t>(INT_MAX)) {
    return Error(what + ": " + std::to_string(bytes.size()) + " bytes is more than protobuf can parse");
  }
  if (!msg.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return Error(what + ": " + std::to_string(bytes.size()) + " bytes do not parse as this message");
  }
  return Status::ok();
}

Result<std::uint64_t> readTimestamp(bool present, const google::protobuf::Timestamp& ts, const std::string& where) {
  if (!present) return std::uint64_t{0};
  if (ts.seconds() < 0 || ts.nanos() < 0 || ts.nanos() >= static_cast<std::int32_t>(kNsPerS)) {
    return Error(where + ": " + std::to_string(ts.seconds()) + " s " + std::to_string(ts.nanos()) +
                 " ns is not a time after the epoch (seconds >= 0, nanos in 0..999999999)");
  }
  const auto s = static_cast<std::uint64_t>(ts.seconds());
  if (s > (std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(ts.nanos())) / kNsPerS) {
    return Error(where + ": " + std::to_string(ts.seconds()) + " s does not fit in 64-bit nanoseconds");
  }
  return s * kNsPerS + static_cast<std::uint64_t>(ts.nanos());
}

Result<Eigen::Quaterniond> readQuaternion(bool present, const fg::Quaternion& q, const std::string& where) {
  if (!present) return Error(where + ": missing");
  const Eigen::Quaterniond out(q.w(), q.x(), q.y(), q.z());
  const double norm = out.norm();
  if (!std::isfinite(norm)) return Error(where + ": not finite");
  if (norm < 1e-12) return Error(where + ": zero quaternion");
  return out.normalized();
}

Result<Eigen::Vector3d> readVector(const fg::Vector3& v, const std::string& where) {
  const Eigen::Vector3d out(v.x(), v.y(), v.z());
  if (!out.allFinite()) return Error(where + ": not finite");
  return out;
}

Result<Eigen::Isometry3d> readRigid(bool has_translation, const fg::Vector3& translation, bool has_rotation,
                                    const fg::Quaternion& rotation, const std::string& t_where,
                                    const std::string& r_where) {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (has_translation) {
    auto v = readVector(translation, t_where);
    if (!v) return v.error();
    t = *v;
  }
  auto q = readQuaternion(has_rotation, rotation, r_where);
  if (!q) return q.error();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q->toRotationMatrix();
  T.translation() = t;
  return T;
}

Result<Eigen::Isometry3d> readPose(bool present, const fg::Pose& pose, const std::string& where) {
  if (!present) return Error(where + ": missing");
  return readRigid(pose.has_position(), pose.position(), pose.has_orientation(), pose.orientation(),
                   where + ".position", where + ".orientation");
}

std::size_t sizeOf(Numeric type) {
  switch (type) {
    case fg::PackedElementField::UINT8:
    case fg::PackedElementField::INT8:
      return 1;
    case fg::PackedElementField::UINT16:
    case fg::PackedElementField::INT16:
      return 2;
    case fg::PackedElementField::UINT32:
    case fg::PackedElementField::INT32:
    case fg::PackedElementField::FLOAT32:
      return 4;
    case fg::PackedElementField::FLOAT64:
      return 8;
    default:
      return 0;
  }
}

bool isInteger(Numeric type) {
  return type != fg::PackedElementField::FLOAT32 && type != fg::PackedElementField::FLOAT64;
}

template <class U>
U getLittleEndian(const unsigned char* in) {
  U bits = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i) bits = static_cast<U>(bits | (static_cast<U>(in[i]) << (8 * i)));
  return bits;
}

template <class T, class U>
T getAs(const unsigned char* in) {
  const U bits = getLittleEndian<U>(in);
  T v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// One field value as double (exact for every integer type up to 32 bits and for both float types).
double readNumber(const unsigned char* in, Numeric type) {
  switch (type) {
    case fg::PackedElementField::UINT8:
      return in[0];
    case fg::PackedElementField::INT8:
      return getAs<std::int8_t, std::uint8_t>(in);
    case fg::PackedElementField::UINT16:
      return getLittleEndian<std::uint16_t>(in);
    case fg::PackedElementField::INT16:
      return getAs<std::int16_t, std::uint16_t>(in);
    case fg::PackedElementField::UINT32:
      return getLittleEndian<std::uint32_t>(in);
    case fg::PackedElementField::INT32:
      return getAs<std::int32_t, std::uint32_t>(in);
    case fg::PackedElementField::FLOAT32:
      return getAs<float, std::uint32_t>(in);
    case fg::PackedElementField::FLOAT64:
      return getAs<double, std::uint64_t>(in);
    default:
      return 0.0;
  }
}

// The largest value of an unsigned integer type: "no line" in a scan field.
std::optional<double> noLineValue(Numeric type) {
  switch (type) {
    case fg::PackedElementField::UINT8:
      return 255.0;
    case fg::PackedElementField::UINT16:
      return static_cast<double>(kNoLine16);
    case fg::PackedElementField::UINT32:
      return static_cast<double>(kNoLine32);
    default:
      return std::nullopt;
  }
}

struct FieldSlot {
  std::uint32_t offset = 0;
  Numeric type = fg::PackedElementField::UNKNOWN;
};

const char* kPoseInFrame = "foxglove.PoseInFrame";
const char* kPosesInFrame = "foxglove.PosesInFrame";
const char* kFrameTransform = "foxglove.FrameTransform";
const char* kPointCloud = "foxglove.PointCloud";
const char* kSceneUpdate = "foxglove.SceneUpdate";

}  // namespace

// ---- encoders ----

std::string encodePoseInFrame(std::uint64_t timestamp_ns, const std::string& frame_id,
                              const Eigen::Isometry3d& T_frame_pose) {
  fg::PoseInFrame msg;
  setTimestamp(timestamp_ns, msg.mutable_timestamp());
  msg.set_frame_id(frame_id);
  setPose(T_frame_pose, msg.mutable_pose());
  return msg.SerializeAsString();
}

std::string encodePosesInFrame(std::uint64_t timestamp_ns, const std::string& frame_id,
                               const std::vector<Eigen::Isometry3d>& T_frame_poses) {
  fg::PosesInFrame msg;
  setTimestamp(timestamp_ns, msg.mutable_timestamp());
  msg.set_frame_id(frame_id);
  for (const auto& T : T_frame_poses) setPose(T, msg.add_poses());
  return msg.SerializeAsString();
}

std::string encodeFrameTransform(std::uint64_t timestamp_ns, const std::string& parent_frame_id,
                                 const std::string& child_frame_id, const Eigen::Isometry3d& T_parent_child) {
  fg::FrameTransform msg;
  setTimestamp(timestamp_ns, msg.mutable_timestamp());
  msg.set_parent_frame_id(parent_frame_id);
  msg.set_child_frame_id(child_frame_id);
  fg::Pose pose;
  setPose(T_parent_child, &pose);
  *msg.mutable_translation() = pose.position();
  *msg.mutable_rotation() = pose.orientation();
  return msg.SerializeAsString();
}

std::string encodePointCloud(std::uint64_t timestamp_ns, const std::string& frame_id, const PointCloud& cloud) {
  if (Status s = cloud.validate(); !s) throw std::invalid_argument("encodePointCloud: " + s.message());
  bool lines_fit_16 = true;
  for (std::size_t i = 0; i < cloud.line.size(); ++i) {
    if (cloud.line[i] < -1) {
      throw std::invalid_argument("encodePointCloud: line[" + std::to_string(i) +
                                  "] = " + std::to_string(cloud.line[i]) + " (expected >= 0, or -1 for none)");
    }
    if (cloud.line[i] >= static_cast<std::int32_t>(kNoLine16)) lines_fit_16 = false;
  }

  fg::PointCloud msg;
  setTimestamp(timestamp_ns, msg.mutable_timestamp());
  msg.set_frame_id(frame_id);
  const Eigen::Vector3d origin = originOf(cloud.points);
  setPose(Eigen::Isometry3d(Eigen::Translation3d(origin)), msg.mutable_pose());

  std::uint32_t offset = 0;
  for (const char* axis : {"x", "y", "z"}) {
    addField(msg, axis, offset, fg::PackedElementField::FLOAT32);
    offset += 4;
  }
  const std::uint32_t intensity_offset = offset;
  if (cloud.hasIntensity()) {
    addField(msg, "intensity", offset, fg::PackedElementField::FLOAT32);
    offset += 4;
  }
  const std::uint32_t scan_offset = offset;
  if (cloud.hasLine()) {
    addField(msg, "scan", offset, lines_fit_16 ? fg::PackedElementField::UINT16 : fg::PackedElementField::UINT32);
    offset += lines_fit_16 ? 2 : 4;
  }
  const std::uint32_t ground_offset = offset;
  if (cloud.hasLabel()) {
    addField(msg, "ground", offset, fg::PackedElementField::UINT8);
    offset += 1;
  }
  const std::uint32_t stride = offset;
  msg.set_point_stride(stride);

  std::string data(cloud.size() * stride, '\0');
  auto* out = reinterpret_cast<unsigned char*>(data.data());
  for (std::size_t i = 0; i < cloud.size(); ++i, out += stride) {
    const Eigen::Vector3d local = cloud.points[i] - origin;
    for (int k = 0; k < 3; ++k) putFloat32(static_cast<float>(local[k]), out + 4 * k);
    if (cloud.hasIntensity()) putFloat32(cloud.intensity[i], out + intensity_offset);
    if (cloud.hasLine()) {
      const std::int32_t line = cloud.line[i];
      if (lines_fit_16) {
        putLittleEndian<std::uint16_t>(line < 0 ? kNoLine16 : static_cast<std::uint16_t>(line), out + scan_offset);
      } else {
        putLittleEndian<std::uint32_t>(line < 0 ? kNoLine32 : static_cast<std::uint32_t>(line), out + scan_offset);
      }
    }
    if (cloud.hasLabel()) {
      const PointLabel label = cloud.label[i];
      out[ground_offset] = label == PointLabel::Ground      ? kGround
                           : label == PointLabel::NonGround ? kNonGround
                                                            : kUnknownGround;
    }
  }
  msg.set_data(std::move(data));
  return msg.SerializeAsString();
}

std::string encodeTerrainSceneUpdate(std::uint64_t timestamp_ns, const std::string& frame_id,
                                     const std::string& entity_id, const std::vector<Eigen::Vector3d>& vertices,
                                     const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                     const std::vector<Eigen::Vector4f>& colors_rgba) {
  const std::string where = "encodeTerrainSceneUpdate(" + entity_id + ")";
  if (!colors_rgba.empty() && colors_rgba.size() != vertices.size()) {
    throw std::invalid_argument(where + ": " + std::to_string(colors_rgba.size()) + " colours for " +
                                std::to_string(vertices.size()) + " vertices");
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) throw std::invalid_argument(where + ": vertex " + std::to_string(i) + " not finite");
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (std::uint32_t v : triangles[i]) {
      if (v >= vertices.size()) {
        throw std::invalid_argument(where + ": triangle " + std::to_string(i) + " uses vertex " + std::to_string(v) +
                                    " of " + std::to_string(vertices.size()));
      }
    }
  }

  fg::SceneUpdate msg;
  fg::SceneEntity* entity = msg.add_entities();
  setTimestamp(timestamp_ns, entity->mutable_timestamp());
  entity->set_frame_id(frame_id);
  entity->set_id(entity_id);
  entity->mutable_lifetime();  // zero: kept until replaced
  entity->set_frame_locked(false);

  fg::TriangleListPrimitive* prim = entity->add_triangles();
  const Eigen::Vector3d origin = originOf(vertices);
  setPose(Eigen::Isometry3d(Eigen::Translation3d(origin)), prim->mutable_pose());
  prim->mutable_points()->Reserve(static_cast<int>(vertices.size()));
  for (const auto& v : vertices) {
    fg::Point3* p = prim->add_points();
    p->set_x(v.x() - origin.x());
    p->set_y(v.y() - origin.y());
    p->set_z(v.z() - origin.z());
  }
  if (colors_rgba.empty()) {
    fg::Color* c = prim->mutable_color();
    c->set_r(1.0);
    c->set_g(1.0);
    c->set_b(1.0);
    c->set_a(1.0);
  }
  for (const auto& rgba : colors_rgba) {
    fg::Color* c = prim->add_colors();
    c->set_r(rgba[0]);
    c->set_g(rgba[1]);
    c->set_b(rgba[2]);
    c->set_a(rgba[3]);
  }
  prim->mutable_indices()->Reserve(static_cast<int>(3 * triangles.size()));
  for (const auto& tri : triangles) {
    for (std::uint32_t v : tri) prim->add_indices(v);
  }
  return msg.SerializeAsString();
}

// ---- decoders ----

Result<PoseInFrame> decodePoseInFrame(std::string_view bytes) {
  fg::PoseInFrame msg;
  TILAM_RETURN_IF_ERROR(parse(bytes, msg, kPoseInFrame));
  PoseInFrame out;
  auto t = readTimestamp(msg.has_timestamp(), msg.timestamp(), std::string(kPoseInFrame) + ".timestamp");
  if (!t) return t.error();
  out.timestamp_ns = *t;
  out.frame_id = msg.frame_id();
  auto T = readPose(msg.has_pose(), msg.pose(), std::string(kPoseInFrame) + ".pose");
  if (!T) return T.error();
  out.T_frame_pose = *T;
  return out;
}

Result<PosesInFrame> decodePosesInFrame(std::string_view bytes) {
  fg::PosesInFrame msg;
  TILAM_RETURN_IF_ERROR(parse(bytes, msg, kPosesInFrame));
  PosesInFrame out;
  auto t = readTimestamp(msg.has_timestamp(), msg.timestamp(), std::string(kPosesInFrame) + ".timestamp");
  if (!t) return t.error();
  out.timestamp_ns = *t;
  out.frame_id = msg.frame_id();
  out.T_frame_poses.reserve(static_cast<std::size_t>(msg.poses_size()));
  for (int i = 0; i < msg.poses_size(); ++i) {
    auto T = readPose(true, msg.poses(i), std::string(kPosesInFrame) + ".poses[" + std::to_string(i) + "]");
    if (!T) return T.error();
    out.T_frame_poses.push_back(*T);
  }
  return out;
}

Result<FrameTransform> decodeFrameTransform(std::string_view bytes) {
  fg::FrameTransform msg;
  TILAM_RETURN_IF_ERROR(parse(bytes, msg, kFrameTransform));
  FrameTransform out;
  const std::string name = kFrameTransform;
  auto t = readTimestamp(msg.has_timestamp(), msg.timestamp(), name + ".timestamp");
  if (!t) return t.error();
  out.timestamp_ns = *t;
  out.parent_frame_id = msg.parent_frame_id();
  out.child_frame_id = msg.child_frame_id();
  auto T = readRigid(msg.has_translation(), msg.translation(), msg.has_rotation(), msg.rotation(),
                     name + ".translation", name + ".rotation");
  if (!T) return T.error();
  out.T_parent_child = *T;
  return out;
}

Result<StampedPointCloud> decodePointCloud(std::string_view bytes) {
  fg::PointCloud msg;
  TILAM_RETURN_IF_ERROR(parse(bytes, msg, kPointCloud));
  const std::string name = kPointCloud;
  StampedPointCloud out;
  auto t = readTimestamp(msg.has_timestamp(), msg.timestamp(), name + ".timestamp");
  if (!t) return t.error();
  out.timestamp_ns = *t;
  out.frame_id = msg.frame_id();
  // An absent pose is the identity (the coordinates are in frame_id itself).
  Eigen::Isometry3d T_frame_cloud = Eigen::Isometry3d::Identity();
  if (msg.has_pose()) {
    auto T = readPose(true, msg.pose(), name + ".pose");
    if (!T) return T.error();
    T_frame_cloud = *T;
  }

  const std::uint32_t stride = msg.point_stride();
  const std::string& data = msg.data();
  if (stride == 0 ? !data.empty() : data.size() % stride != 0) {
    return Error(name + ": data is " + std::to_string(data.size()) + " bytes, not a multiple of point_stride " +
                 std::to_string(stride));
  }

  std::optional<FieldSlot> x, y, z, intensity, ground, scan;
  for (int i = 0; i < msg.fields_size(); ++i) {
    const fg::PackedElementField& f = msg.fields(i);
    const std::string where = name + ".fields[" + std::to_string(i) + "] '" + f.name() + "'";
    const std::size_t size = sizeOf(f.type());
    if (size == 0) return Error(where + ": unknown numeric type " + std::to_string(static_cast<int>(f.type())));
    if (static_cast<std::uint64_t>(f.offset()) + size > stride) {
      return Error(where + ": offset " + std::to_string(f.offset()) + " + " + std::to_string(size) +
                   " bytes does not fit in point_stride " + std::to_string(stride));
    }
    std::optional<FieldSlot>* slot = f.name() == "x"           ? &x
                                     : f.name() == "y"         ? &y
                                     : f.name() == "z"         ? &z
                                     : f.name() == "intensity" ? &intensity
                                     : f.name() == "ground"    ? &ground
                                     : f.name() == "scan"      ? &scan
                                                               : nullptr;
    if (slot == nullptr) continue;
    if (slot->has_value()) return Error(where + ": field named twice");
    const bool coordinate = slot == &x || slot == &y || slot == &z;
    if (coordinate && isInteger(f.type())) return Error(where + ": expected FLOAT32 or FLOAT64");
    if ((slot == &ground || slot == &scan) && !isInteger(f.type())) return Error(where + ": expected an integer type");
    *slot = FieldSlot{f.offset(), f.type()};
  }
  if ((x ? 1 : 0) + (y ? 1 : 0) + (z ? 1 : 0) < 2) {
    return Error(name + ".fields: fewer than two of the coordinate fields 'x', 'y', 'z'");
  }

  const std::size_t n = stride == 0 ? 0 : data.size() / stride;
  PointCloud& cloud = out.cloud;
  cloud.points.resize(n);
  if (intensity) cloud.intensity.resize(n);
  if (scan) cloud.line.resize(n);
  if (ground) cloud.label.resize(n);
  const auto* base = reinterpret_cast<const unsigned char*>(data.data());
  const std::optional<double> no_line = scan ? noLineValue(scan->type) : std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = base + i * stride;
    const auto coordinate = [p](const std::optional<FieldSlot>& f) {
      return f ? readNumber(p + f->offset, f->type) : 0.0;
    };
    const Eigen::Vector3d local(coordinate(x), coordinate(y), coordinate(z));
    if (!local.allFinite()) return Error(name + ".data: point " + std::to_string(i) + " is not finite");
    cloud.points[i] = T_frame_cloud * local;
    if (intensity) cloud.intensity[i] = static_cast<float>(readNumber(p + intensity->offset, intensity->type));
    if (scan) {
      const double v = readNumber(p + scan->offset, scan->type);
      if (no_line && v == *no_line) {
        cloud.line[i] = -1;
      } else if (v < -1.0 || v > static_cast<double>(std::numeric_limits<std::int32_t>::max())) {
        return Error(name + ".data: point " + std::to_string(i) + ": scan " + std::to_string(v) +
                     " is not a line index");
      } else {
        cloud.line[i] = static_cast<std::int32_t>(v);
      }
    }
    if (ground) {
      const double v = readNumber(p + ground->offset, ground->type);
      cloud.label[i] = v == kGround      ? PointLabel::Ground
                       : v == kNonGround ? PointLabel::NonGround
                                         : PointLabel::Unknown;
    }
  }
  return out;
}

Result<SceneUpdate> decodeSceneUpdate(std::string_view bytes) {
  fg::SceneUpdate msg;
  TILAM_RETURN_IF_ERROR(parse(bytes, msg, kSceneUpdate));
  const std::string name = kSceneUpdate;
  SceneUpdate out;
  for (const auto& d : msg.deletions()) {
    if (d.type() == fg::SceneEntityDeletion::ALL) {
      out.delete_all = true;
    } else {
      out.deleted_ids.push_back(d.id());
    }
  }
  for (int e = 0; e < msg.entities_size(); ++e) {
    const fg::SceneEntity& entity = msg.entities(e);
    const std::string ewhere = name + ".entities[" + std::to_string(e) + "]";
    SceneEntityTriangles tri;
    auto t = readTimestamp(entity.has_timestamp(), entity.timestamp(), ewhere + ".timestamp");
    if (!t) return t.error();
    tri.timestamp_ns = *t;
    tri.frame_id = entity.frame_id();
    tri.id = entity.id();
    bool any_color = false;
    for (int k = 0; k < entity.triangles_size(); ++k) {
      const fg::TriangleListPrimitive& prim = entity.triangles(k);
      const std::string where = ewhere + ".triangles[" + std::to_string(k) + "]";
      // An absent pose puts the points in the entity's frame directly.
      Eigen::Isometry3d T_frame_prim = Eigen::Isometry3d::Identity();
      if (prim.has_pose()) {
        auto T = readPose(true, prim.pose(), where + ".pose");
        if (!T) return T.error();
        T_frame_prim = *T;
      }
      const auto n_points = static_cast<std::size_t>(prim.points_size());
      if (prim.colors_size() != 0 && static_cast<std::size_t>(prim.colors_size()) != n_points) {
        return Error(where + ".colors: " + std::to_string(prim.colors_size()) + " colours for " +
                     std::to_string(n_points) + " points");
      }
      const std::size_t n_indices = prim.indices_size() != 0 ? static_cast<std::size_t>(prim.indices_size()) : n_points;
      if (n_indices % 3 != 0) {
        return Error(where + (prim.indices_size() != 0 ? ".indices: " : ".points: ") + std::to_string(n_indices) +
                     " is not a multiple of 3");
      }
      const auto first = static_cast<std::uint32_t>(tri.vertices.size());
      for (const auto& p : prim.points()) {
        const Eigen::Vector3d local(p.x(), p.y(), p.z());
        if (!local.allFinite()) return Error(where + ".points: a point is not finite");
        tri.vertices.push_back(T_frame_prim * local);
      }
      // Per-vertex colours, else the solid colour, else white; dropped below when no primitive had any.
      const bool has_colors = prim.colors_size() != 0 || prim.has_color();
      any_color = any_color || has_colors;
      for (std::size_t i = 0; i < n_points; ++i) {
        if (!has_colors) {
          tri.colors_rgba.emplace_back(Eigen::Vector4f::Ones());
          continue;
        }
        const fg::Color& c = prim.colors_size() != 0 ? prim.colors(static_cast<int>(i)) : prim.color();
        tri.colors_rgba.emplace_back(static_cast<float>(c.r()), static_cast<float>(c.g()), static_cast<float>(c.b()),
                                     static_cast<float>(c.a()));
      }
      for (std::size_t i = 0; i < n_indices; i += 3) {
        std::array<std::uint32_t, 3> t3{};
        for (std::size_t j = 0; j < 3; ++j) {
          const std::uint32_t v =
              prim.indices_size() != 0 ? prim.indices(static_cast<int>(i + j)) : static_cast<std::uint32_t>(i + j);
          if (v >= n_points) {
            return Error(where + ".indices[" + std::to_string(i + j) + "]: " + std::to_string(v) + " is not below " +
                         std::to_string(n_points) + " points");
          }
          t3[j] = first + v;
        }
        tri.triangles.push_back(t3);
      }
    }
    if (!any_color) tri.colors_rgba.clear();
    out.entities.push_back(std::move(tri));
  }
  return out;
}

}  // namespace tilam::foxglove

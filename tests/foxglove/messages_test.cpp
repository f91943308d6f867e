#include "tilam/foxglove/messages.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "tilam/foxglove/schemas.h"

namespace tilam::foxglove {
namespace {

namespace gp = google::protobuf;

Eigen::Isometry3d randomPose(std::mt19937& rng, double translation_scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  T.translation() = translation_scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
  return T;
}

void expectSamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol) {
  EXPECT_LE((a.translation() - b.translation()).norm(), tol);
  EXPECT_LE((a.linear() - b.linear()).norm(), 1e-12);
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// An independent reader and writer of our messages: protobuf's reflection over a pool built from the
// FileDescriptorSet we advertise (not the generated classes the library uses).
class Reflection {
 public:
  explicit Reflection(const std::string& schema) {
    auto bytes = fileDescriptorSet(schema);
    if (!bytes) throw std::runtime_error(bytes.message());
    gp::FileDescriptorSet set;
    if (!set.ParseFromString(*bytes)) throw std::runtime_error("FileDescriptorSet does not parse");
    for (const auto& f : set.file()) {
      if (pool_.BuildFile(f) == nullptr) throw std::runtime_error(f.name() + " does not build");
    }
    descriptor_ = pool_.FindMessageTypeByName(schema);
    if (descriptor_ == nullptr) throw std::runtime_error(schema + " not in its set");
  }

  std::unique_ptr<gp::Message> make() const {
    return std::unique_ptr<gp::Message>(factory_.GetPrototype(descriptor_)->New());
  }

  std::unique_ptr<gp::Message> parse(const std::string& bytes) const {
    auto m = make();
    if (!m->ParseFromString(bytes)) throw std::runtime_error("does not parse");
    return m;
  }

 private:
  gp::DescriptorPool pool_;
  mutable gp::DynamicMessageFactory factory_;
  const gp::Descriptor* descriptor_ = nullptr;
};

const gp::FieldDescriptor* field(const gp::Message& m, const char* name) {
  const gp::FieldDescriptor* f = m.GetDescriptor()->FindFieldByName(name);
  if (f == nullptr) throw std::runtime_error(std::string("no field ") + name);
  return f;
}
const gp::Message& sub(const gp::Message& m, const char* name) {
  return m.GetReflection()->GetMessage(m, field(m, name));
}
gp::Message* mutableSub(gp::Message& m, const char* name) {
  return m.GetReflection()->MutableMessage(&m, field(m, name));
}
double getDouble(const gp::Message& m, const char* name) { return m.GetReflection()->GetDouble(m, field(m, name)); }
void setDouble(gp::Message& m, const char* name, double v) { m.GetReflection()->SetDouble(&m, field(m, name), v); }

// Appends a PackedElementField to a PointCloud built by reflection.
void addPackedField(gp::Message& cloud, const char* name, std::uint32_t offset, int type) {
  gp::Message* f = cloud.GetReflection()->AddMessage(&cloud, field(cloud, "fields"));
  f->GetReflection()->SetString(f, field(*f, "name"), name);
  f->GetReflection()->SetUInt32(f, field(*f, "offset"), offset);
  f->GetReflection()->SetEnumValue(f, field(*f, "type"), type);
}

constexpr int kUint8 = 1;
constexpr int kInt8 = 2;
constexpr int kUint16 = 3;
constexpr int kUint32 = 5;
constexpr int kFloat32 = 7;
constexpr int kFloat64 = 8;

// ---- poses and transforms ----

TEST(FoxglovePose, PoseInFrameRoundTripsExactlyInDouble) {
  std::mt19937 rng(1);
  for (std::uint64_t t_ns :
       {std::uint64_t{0}, std::uint64_t{1'734'400'000'123'456'789ULL}, std::numeric_limits<std::uint64_t>::max()}) {
    const Eigen::Isometry3d T = randomPose(rng, 5e6);
    auto decoded = decodePoseInFrame(encodePoseInFrame(t_ns, "map", T));
    ASSERT_TRUE(decoded) << decoded.message();
    EXPECT_EQ(decoded->timestamp_ns, t_ns);
    EXPECT_EQ(decoded->frame_id, "map");
    expectSamePose(decoded->T_frame_pose, T, 1e-9);
  }
}

TEST(FoxglovePose, PoseInFrameWireFieldsAreTheSchemaFields) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  const Reflection r("foxglove.PoseInFrame");
  auto m = r.parse(encodePoseInFrame(2'500'000'001ULL, "odom", T));
  const gp::Message& ts = sub(*m, "timestamp");
  EXPECT_EQ(ts.GetReflection()->GetInt64(ts, field(ts, "seconds")), 2);
  EXPECT_EQ(ts.GetReflection()->GetInt32(ts, field(ts, "nanos")), 500'000'001);
  EXPECT_EQ(m->GetReflection()->GetString(*m, field(*m, "frame_id")), "odom");
  const gp::Message& position = sub(sub(*m, "pose"), "position");
  EXPECT_EQ(getDouble(position, "x"), 1.0);
  EXPECT_EQ(getDouble(position, "y"), 2.0);
  EXPECT_EQ(getDouble(position, "z"), 3.0);
  const gp::Message& q = sub(sub(*m, "pose"), "orientation");
  EXPECT_NEAR(getDouble(q, "x"), 0.0, 1e-15);
  EXPECT_NEAR(getDouble(q, "y"), 0.0, 1e-15);
  EXPECT_NEAR(getDouble(q, "z"), std::sin(0.25), 1e-15);
  EXPECT_NEAR(getDouble(q, "w"), std::cos(0.25), 1e-15);
}

TEST(FoxglovePose, PosesInFrameRoundTripsEveryPoseInOrder) {
  std::mt19937 rng(2);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 50; ++i) poses.push_back(randomPose(rng, 5e5));
  auto decoded = decodePosesInFrame(encodePosesInFrame(42, "world", poses));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->timestamp_ns, 42u);
  EXPECT_EQ(decoded->frame_id, "world");
  ASSERT_EQ(decoded->T_frame_poses.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) expectSamePose(decoded->T_frame_poses[i], poses[i], 1e-9);

  auto empty = decodePosesInFrame(encodePosesInFrame(0, "world", {}));
  ASSERT_TRUE(empty) << empty.message();
  EXPECT_TRUE(empty->T_frame_poses.empty());
}

TEST(FoxglovePose, FrameTransformRoundTripsParentChildAndTransform) {
  std::mt19937 rng(3);
  const Eigen::Isometry3d T = randomPose(rng, 10.0);
  auto decoded = decodeFrameTransform(encodeFrameTransform(7'000'000'000ULL, "map", "base_link", T));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->timestamp_ns, 7'000'000'000ULL);
  EXPECT_EQ(decoded->parent_frame_id, "map");
  EXPECT_EQ(decoded->child_frame_id, "base_link");
  expectSamePose(decoded->T_parent_child, T, 1e-12);
}

TEST(FoxglovePose, MissingOrZeroOrientationIsAnErrorNamingTheField) {
  const Reflection r("foxglove.PoseInFrame");
  auto m = r.make();
  setDouble(*mutableSub(*mutableSub(*m, "pose"), "position"), "x", 1.0);
  auto decoded = decodePoseInFrame(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "foxglove.PoseInFrame.pose.orientation")) << decoded.message();

  mutableSub(*mutableSub(*m, "pose"), "orientation");  // present, all zero
  decoded = decodePoseInFrame(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "zero quaternion")) << decoded.message();

  auto no_pose = decodePoseInFrame(r.make()->SerializeAsString());
  ASSERT_FALSE(no_pose);
  EXPECT_TRUE(contains(no_pose.message(), "foxglove.PoseInFrame.pose: missing")) << no_pose.message();
}

TEST(FoxglovePose, NonUnitQuaternionIsNormalized) {
  const Reflection r("foxglove.FrameTransform");
  auto m = r.make();
  setDouble(*mutableSub(*m, "rotation"), "w", 2.0);
  auto decoded = decodeFrameTransform(m->SerializeAsString());
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_LE((decoded->T_parent_child.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

TEST(FoxglovePose, NegativeTimestampIsAnErrorNamingTheField) {
  const Reflection r("foxglove.PoseInFrame");
  auto m = r.parse(encodePoseInFrame(0, "map", Eigen::Isometry3d::Identity()));
  gp::Message* ts = mutableSub(*m, "timestamp");
  ts->GetReflection()->SetInt64(ts, field(*ts, "seconds"), -1);
  auto decoded = decodePoseInFrame(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "foxglove.PoseInFrame.timestamp")) << decoded.message();
}

// ---- point clouds ----

PointCloud randomCloud(std::mt19937& rng, std::size_t n, const Eigen::Vector3d& centre, double extent_m) {
  std::uniform_real_distribution<double> u(-extent_m, extent_m);
  std::uniform_int_distribution<int> label(-1, 1);
  std::uniform_int_distribution<int> line(-1, 400);
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points.push_back(centre + Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng)));
    cloud.intensity.push_back(static_cast<float>(std::abs(u(rng))));
    cloud.line.push_back(line(rng));
    cloud.label.push_back(static_cast<PointLabel>(label(rng)));
  }
  return cloud;
}

void expectSameCloud(const PointCloud& decoded, const PointCloud& cloud, double tol_m) {
  ASSERT_EQ(decoded.size(), cloud.size());
  double worst_m = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    worst_m = std::max(worst_m, (decoded.points[i] - cloud.points[i]).norm());
  EXPECT_LE(worst_m, tol_m);
  EXPECT_EQ(decoded.intensity, cloud.intensity);
  EXPECT_EQ(decoded.line, cloud.line);
  EXPECT_EQ(decoded.label, cloud.label);
}

TEST(FoxglovePointCloud, RoundTripKeepsEveryAttribute) {
  std::mt19937 rng(4);
  const PointCloud cloud = randomCloud(rng, 1000, Eigen::Vector3d(3.0, -2.0, 0.5), 20.0);
  auto decoded = decodePointCloud(encodePointCloud(123, "laser", cloud));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->timestamp_ns, 123u);
  EXPECT_EQ(decoded->frame_id, "laser");
  expectSameCloud(decoded->cloud, cloud, 1e-5);
}

TEST(FoxglovePointCloud, UtmScaleCoordinatesRoundTripWithinOneMillimetre) {
  std::mt19937 rng(5);
  for (double scale : {5e5, 5e6}) {
    SCOPED_TRACE(scale);
    // A 200 m wide cloud: FLOAT32 of absolute coordinates would be off by up to 0.25 m at 5e6.
    const PointCloud cloud = randomCloud(rng, 2000, Eigen::Vector3d(scale, scale, 300.0), 100.0);
    auto decoded = decodePointCloud(encodePointCloud(0, "utm", cloud));
    ASSERT_TRUE(decoded) << decoded.message();
    expectSameCloud(decoded->cloud, cloud, 1e-3);
  }
}

TEST(FoxglovePointCloud, AbsentAttributesAreAbsentFields) {
  PointCloud cloud;
  cloud.points = {{1.0, 2.0, 3.0}};
  const std::string bytes = encodePointCloud(0, "map", cloud);
  const Reflection r("foxglove.PointCloud");
  auto m = r.parse(bytes);
  EXPECT_EQ(m->GetReflection()->FieldSize(*m, field(*m, "fields")), 3);
  EXPECT_EQ(m->GetReflection()->GetUInt32(*m, field(*m, "point_stride")), 12u);
  auto decoded = decodePointCloud(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_FALSE(decoded->cloud.hasIntensity());
  EXPECT_FALSE(decoded->cloud.hasLine());
  EXPECT_FALSE(decoded->cloud.hasLabel());
  EXPECT_EQ(decoded->cloud.points[0], Eigen::Vector3d(1.0, 2.0, 3.0));
}

TEST(FoxglovePointCloud, EmptyCloudRoundTripsWithItsFields) {
  PointCloud cloud;
  auto decoded = decodePointCloud(encodePointCloud(1, "map", cloud));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_TRUE(decoded->cloud.empty());
  EXPECT_EQ(decoded->frame_id, "map");
}

TEST(FoxglovePointCloud, LinesBeyondSixteenBitsUseUint32AndKeepNone) {
  PointCloud cloud;
  cloud.points = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {2.0, 0.0, 0.0}};
  cloud.line = {70000, -1, 65534};
  const std::string bytes = encodePointCloud(0, "map", cloud);
  const Reflection r("foxglove.PointCloud");
  auto m = r.parse(bytes);
  const gp::Message& scan = m->GetReflection()->GetRepeatedMessage(*m, field(*m, "fields"), 3);
  EXPECT_EQ(scan.GetReflection()->GetString(scan, field(scan, "name")), "scan");
  EXPECT_EQ(scan.GetReflection()->GetEnumValue(scan, field(scan, "type")), kUint32);
  auto decoded = decodePointCloud(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->cloud.line, cloud.line);
}

// Two points with every attribute, compared byte by byte with the layout of messages.h worked out by hand:
// bounding-box centre (2, -0.75, 3.5) floors to the origin (2, -1, 3).
TEST(FoxglovePointCloud, TwoPointLayoutMatchesHandComputedBytes) {
  PointCloud cloud;
  cloud.points = {{1.5, -2.25, 3.0}, {2.5, 0.75, 4.0}};
  cloud.intensity = {10.0f, 255.0f};
  cloud.line = {3, -1};
  cloud.label = {PointLabel::Ground, PointLabel::Unknown};
  const Reflection r("foxglove.PointCloud");
  auto m = r.parse(encodePointCloud(0, "map", cloud));

  const gp::Message& position = sub(sub(*m, "pose"), "position");
  EXPECT_EQ(getDouble(position, "x"), 2.0);
  EXPECT_EQ(getDouble(position, "y"), -1.0);
  EXPECT_EQ(getDouble(position, "z"), 3.0);
  const gp::Message& q = sub(sub(*m, "pose"), "orientation");
  EXPECT_EQ(getDouble(q, "w"), 1.0);
  EXPECT_EQ(getDouble(q, "x"), 0.0);

  const std::vector<std::tuple<std::string, std::uint32_t, int>> expected_fields = {
      {"x", 0, kFloat32},          {"y", 4, kFloat32},    {"z", 8, kFloat32},
      {"intensity", 12, kFloat32}, {"scan", 16, kUint16}, {"ground", 18, kUint8}};
  const gp::FieldDescriptor* fields = field(*m, "fields");
  ASSERT_EQ(m->GetReflection()->FieldSize(*m, fields), static_cast<int>(expected_fields.size()));
  for (std::size_t i = 0; i < expected_fields.size(); ++i) {
    const gp::Message& f = m->GetReflection()->GetRepeatedMessage(*m, fields, static_cast<int>(i));
    EXPECT_EQ(f.GetReflection()->GetString(f, field(f, "name")), std::get<0>(expected_fields[i]));
    EXPECT_EQ(f.GetReflection()->GetUInt32(f, field(f, "offset")), std::get<1>(expected_fields[i]));
    EXPECT_EQ(f.GetReflection()->GetEnumValue(f, field(f, "type")), std::get<2>(expected_fields[i]));
  }
  EXPECT_EQ(m->GetReflection()->GetUInt32(*m, field(*m, "point_stride")), 19u);

  const std::vector<std::uint8_t> expected = {
      // point 0: (-0.5, -1.25, 0) relative to the origin
      0x00, 0x00, 0x00, 0xBF,  // x = -0.5f   (0xBF000000)
      0x00, 0x00, 0xA0, 0xBF,  // y = -1.25f  (0xBFA00000)
      0x00, 0x00, 0x00, 0x00,  // z = 0.0f
      0x00, 0x00, 0x20, 0x41,  // intensity = 10.0f (0x41200000)
      0x03, 0x00,              // scan = 3
      0x01,                    // ground
      // point 1: (0.5, 1.75, 1)
      0x00, 0x00, 0x00, 0x3F,  // x = 0.5f   (0x3F000000)
      0x00, 0x00, 0xE0, 0x3F,  // y = 1.75f  (0x3FE00000)
      0x00, 0x00, 0x80, 0x3F,  // z = 1.0f   (0x3F800000)
      0x00, 0x00, 0x7F, 0x43,  // intensity = 255.0f (0x437F0000)
      0xFF, 0xFF,              // scan = none
      0xFF,                    // ground unknown
  };
  const std::string data = m->GetReflection()->GetString(*m, field(*m, "data"));
  ASSERT_EQ(data.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(static_cast<std::uint8_t>(data[i]), expected[i]) << "byte " << i;
  }
}

// Another producer's layout: FLOAT64 y first, FLOAT32 x behind padding, no z, INT8 ground, a foreign field,
// and a rotated pose.
TEST(FoxglovePointCloud, DecoderReadsAnyLayoutTheSchemaAllows) {
  const Reflection r("foxglove.PointCloud");
  auto m = r.make();
  m->GetReflection()->SetUInt32(m.get(), field(*m, "point_stride"), 20);
  addPackedField(*m, "y", 0, kFloat64);
  addPackedField(*m, "rgb", 8, kUint32);
  addPackedField(*m, "x", 12, kFloat32);
  addPackedField(*m, "ground", 16, kInt8);
  gp::Message* pose = mutableSub(*m, "pose");
  setDouble(*mutableSub(*pose, "position"), "z", 10.0);
  gp::Message* q = mutableSub(*pose, "orientation");  // 90 degrees about z
  setDouble(*q, "z", std::sqrt(0.5));
  setDouble(*q, "w", std::sqrt(0.5));

  std::string data(40, '\0');
  const double y0 = 2.0;
  const float x0 = 1.0f;
  std::memcpy(&data[0], &y0, 8);
  std::memcpy(&data[12], &x0, 4);
  data[16] = 1;
  const double y1 = -3.5;
  const float x1 = 0.25f;
  std::memcpy(&data[20], &y1, 8);
  std::memcpy(&data[32], &x1, 4);
  data[36] = 0;
  m->GetReflection()->SetString(m.get(), field(*m, "data"), data);

  auto decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_TRUE(decoded) << decoded.message();
  ASSERT_EQ(decoded->cloud.size(), 2u);
  // (x, y, 0) rotated by 90 degrees about z is (-y, x, 0), then lifted by 10.
  EXPECT_LE((decoded->cloud.points[0] - Eigen::Vector3d(-2.0, 1.0, 10.0)).norm(), 1e-12);
  EXPECT_LE((decoded->cloud.points[1] - Eigen::Vector3d(3.5, 0.25, 10.0)).norm(), 1e-12);
  EXPECT_EQ(decoded->cloud.label, (std::vector<PointLabel>{PointLabel::Ground, PointLabel::NonGround}));
  EXPECT_FALSE(decoded->cloud.hasIntensity());
}

TEST(FoxglovePointCloud, StrideDataMismatchIsAnErrorNamingTheMessage) {
  PointCloud cloud;
  cloud.points = {{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
  const Reflection r("foxglove.PointCloud");
  auto m = r.parse(encodePointCloud(0, "map", cloud));
  std::string data = m->GetReflection()->GetString(*m, field(*m, "data"));
  m->GetReflection()->SetString(m.get(), field(*m, "data"), data + '\0');
  auto decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.message(), "foxglove.PointCloud: data is 25 bytes, not a multiple of point_stride 12");

  m->GetReflection()->SetString(m.get(), field(*m, "data"), data);
  m->GetReflection()->SetUInt32(m.get(), field(*m, "point_stride"), 0);
  decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "point_stride 0")) << decoded.message();
}

TEST(FoxglovePointCloud, FieldOutsideTheStrideIsAnErrorNamingTheField) {
  const Reflection r("foxglove.PointCloud");
  auto m = r.make();
  m->GetReflection()->SetUInt32(m.get(), field(*m, "point_stride"), 12);
  addPackedField(*m, "x", 0, kFloat32);
  addPackedField(*m, "y", 4, kFloat32);
  addPackedField(*m, "z", 8, kFloat64);
  m->GetReflection()->SetString(m.get(), field(*m, "data"), std::string(24, '\0'));
  auto decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "foxglove.PointCloud.fields[2] 'z'")) << decoded.message();
  EXPECT_TRUE(contains(decoded.message(), "point_stride 12")) << decoded.message();
}

TEST(FoxglovePointCloud, FewerThanTwoOrIntegerCoordinatesAreAnError) {
  const Reflection r("foxglove.PointCloud");
  auto m = r.make();
  m->GetReflection()->SetUInt32(m.get(), field(*m, "point_stride"), 8);
  addPackedField(*m, "x", 0, kFloat32);
  auto decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "fewer than two of the coordinate fields")) << decoded.message();

  addPackedField(*m, "y", 4, kUint32);
  decoded = decodePointCloud(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_TRUE(contains(decoded.message(), "'y': expected FLOAT32 or FLOAT64")) << decoded.message();
}

TEST(FoxglovePointCloud, EncoderRefusesAnInvalidCloud) {
  PointCloud cloud;
  cloud.points = {{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
  cloud.intensity = {1.0f};
  EXPECT_THROW((void)encodePointCloud(0, "map", cloud), std::invalid_argument);
  cloud.intensity.clear();
  cloud.line = {0, -2};
  EXPECT_THROW((void)encodePointCloud(0, "map", cloud), std::invalid_argument);
}

// ---- scene updates ----

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Eigen::Vector4f> colors;
};

// An n x n vertex grid, two triangles per cell, coloured by height.
Mesh gridMesh(int n, const Eigen::Vector3d& corner, double cell_m) {
  Mesh mesh;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double z = 0.1 * std::sin(i) * std::cos(j);
      mesh.vertices.push_back(corner + Eigen::Vector3d(i * cell_m, j * cell_m, z));
      mesh.colors.emplace_back(static_cast<float>(i) / static_cast<float>(n), 0.5f,
                               static_cast<float>(j) / static_cast<float>(n), 1.0f);
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const auto v = static_cast<std::uint32_t>(j * n + i);
      const auto un = static_cast<std::uint32_t>(n);
      mesh.triangles.push_back({v, v + 1, v + un});
      mesh.triangles.push_back({v + 1, v + un + 1, v + un});
    }
  }
  return mesh;
}

TEST(FoxgloveSceneUpdate, TerrainRoundTripsVerticesTrianglesAndColours) {
  const Mesh mesh = gridMesh(20, Eigen::Vector3d(5e5, 5e6, 250.0), 0.5);
  auto decoded =
      decodeSceneUpdate(encodeTerrainSceneUpdate(99, "map", "terrain", mesh.vertices, mesh.triangles, mesh.colors));
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_FALSE(decoded->delete_all);
  EXPECT_TRUE(decoded->deleted_ids.empty());
  ASSERT_EQ(decoded->entities.size(), 1u);
  const SceneEntityTriangles& e = decoded->entities[0];
  EXPECT_EQ(e.timestamp_ns, 99u);
  EXPECT_EQ(e.frame_id, "map");
  EXPECT_EQ(e.id, "terrain");
  ASSERT_EQ(e.vertices.size(), mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) EXPECT_LE((e.vertices[i] - mesh.vertices[i]).norm(), 1e-6);
  EXPECT_EQ(e.triangles, mesh.triangles);
  EXPECT_EQ(e.colors_rgba, mesh.colors);
}

TEST(FoxgloveSceneUpdate, EntityIsNotFrameLockedAndLivesUntilReplaced) {
  const Mesh mesh = gridMesh(3, Eigen::Vector3d::Zero(), 1.0);
  const Reflection r("foxglove.SceneUpdate");
  auto m = r.parse(encodeTerrainSceneUpdate(0, "map", "terrain", mesh.vertices, mesh.triangles, {}));
  ASSERT_EQ(m->GetReflection()->FieldSize(*m, field(*m, "entities")), 1);
  const gp::Message& e = m->GetReflection()->GetRepeatedMessage(*m, field(*m, "entities"), 0);
  EXPECT_FALSE(e.GetReflection()->GetBool(e, field(e, "frame_locked")));
  const gp::Message& lifetime = sub(e, "lifetime");
  EXPECT_EQ(lifetime.GetReflection()->GetInt64(lifetime, field(lifetime, "seconds")), 0);
  EXPECT_EQ(lifetime.GetReflection()->GetInt32(lifetime, field(lifetime, "nanos")), 0);
  EXPECT_EQ(e.GetReflection()->FieldSize(e, field(e, "triangles")), 1);
  const gp::Message& prim = e.GetReflection()->GetRepeatedMessage(e, field(e, "triangles"), 0);
  EXPECT_EQ(prim.GetReflection()->FieldSize(prim, field(prim, "indices")), static_cast<int>(3 * mesh.triangles.size()));
  EXPECT_TRUE(prim.GetReflection()->HasField(prim, field(prim, "color"))) << "no colours given: one solid colour";
}

TEST(FoxgloveSceneUpdate, UnindexedPrimitiveWithOneColourGivesConsecutiveTriangles) {
  const Reflection r("foxglove.SceneUpdate");
  auto m = r.make();
  gp::Message* e = m->GetReflection()->AddMessage(m.get(), field(*m, "entities"));
  e->GetReflection()->SetString(e, field(*e, "id"), "two");
  gp::Message* prim = e->GetReflection()->AddMessage(e, field(*e, "triangles"));
  for (int i = 0; i < 6; ++i) {
    gp::Message* p = prim->GetReflection()->AddMessage(prim, field(*prim, "points"));
    setDouble(*p, "x", i);
  }
  setDouble(*mutableSub(*prim, "color"), "g", 1.0);
  gp::Message* deletion = m->GetReflection()->AddMessage(m.get(), field(*m, "deletions"));
  deletion->GetReflection()->SetString(deletion, field(*deletion, "id"), "old");

  auto decoded = decodeSceneUpdate(m->SerializeAsString());
  ASSERT_TRUE(decoded) << decoded.message();
  EXPECT_EQ(decoded->deleted_ids, std::vector<std::string>{"old"});
  ASSERT_EQ(decoded->entities.size(), 1u);
  const auto& t = decoded->entities[0];
  EXPECT_EQ(t.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {3, 4, 5}}));
  ASSERT_EQ(t.colors_rgba.size(), 6u);
  for (const auto& c : t.colors_rgba) EXPECT_EQ(c, Eigen::Vector4f(0.0f, 1.0f, 0.0f, 0.0f));
  EXPECT_EQ(t.vertices[5], Eigen::Vector3d(5.0, 0.0, 0.0));
}

TEST(FoxgloveSceneUpdate, IndexOutOfRangeIsAnErrorNamingTheField) {
  const Mesh mesh = gridMesh(3, Eigen::Vector3d::Zero(), 1.0);
  const Reflection r("foxglove.SceneUpdate");
  auto m = r.parse(encodeTerrainSceneUpdate(0, "map", "terrain", mesh.vertices, mesh.triangles, mesh.colors));
  gp::Message* e = m->GetReflection()->MutableRepeatedMessage(m.get(), field(*m, "entities"), 0);
  gp::Message* prim = e->GetReflection()->MutableRepeatedMessage(e, field(*e, "triangles"), 0);
  prim->GetReflection()->SetRepeatedUInt32(prim, field(*prim, "indices"), 4, 9);
  auto decoded = decodeSceneUpdate(m->SerializeAsString());
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.message(), "foxglove.SceneUpdate.entities[0].triangles[0].indices[4]: 9 is not below 9 points");
}

TEST(FoxgloveSceneUpdate, EncoderRefusesBadIndicesAndColourCounts) {
  const Mesh mesh = gridMesh(3, Eigen::Vector3d::Zero(), 1.0);
  auto triangles = mesh.triangles;
  triangles[0][1] = 9;
  EXPECT_THROW((void)encodeTerrainSceneUpdate(0, "map", "t", mesh.vertices, triangles, mesh.colors),
               std::invalid_argument);
  auto colors = mesh.colors;
  colors.pop_back();
  EXPECT_THROW((void)encodeTerrainSceneUpdate(0, "map", "t", mesh.vertices, mesh.triangles, colors),
               std::invalid_argument);
}

// ---- malformed bytes ----

TEST(FoxgloveMalformed, EveryTruncatedPoseInFrameIsAnError) {
  const std::string bytes = encodePoseInFrame(1'734'400'000'000'000'000ULL, "map", Eigen::Isometry3d::Identity());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(decodePoseInFrame(bytes.substr(0, n))) << "prefix of " << n << " bytes";
  }
}

TEST(FoxgloveMalformed, EveryTruncatedFrameTransformIsAnError) {
  const std::string bytes = encodeFrameTransform(5, "map", "base", Eigen::Isometry3d::Identity());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(decodeFrameTransform(bytes.substr(0, n))) << "prefix of " << n << " bytes";
  }
}

// A prefix can end between two fields and still parse; then the data field is gone. It must never yield points.
TEST(FoxgloveMalformed, TruncatedPointCloudNeverYieldsPoints) {
  std::mt19937 rng(6);
  const std::string bytes = encodePointCloud(5, "map", randomCloud(rng, 10, Eigen::Vector3d::Zero(), 5.0));
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    auto decoded = decodePointCloud(bytes.substr(0, n));
    if (decoded) {
      EXPECT_TRUE(decoded->cloud.empty()) << "prefix of " << n << " bytes";
    }
  }
}

TEST(FoxgloveMalformed, TruncatedSceneUpdateNeverYieldsMoreTrianglesThanItCanIndex) {
  const Mesh mesh = gridMesh(4, Eigen::Vector3d::Zero(), 1.0);
  const std::string bytes = encodeTerrainSceneUpdate(0, "map", "t", mesh.vertices, mesh.triangles, mesh.colors);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    auto decoded = decodeSceneUpdate(bytes.substr(0, n));
    if (!decoded) continue;
    for (const auto& e : decoded->entities) {
      for (const auto& t : e.triangles) {
        for (auto v : t) EXPECT_LT(v, e.vertices.size()) << "prefix of " << n << " bytes";
      }
    }
  }
}

TEST(FoxgloveMalformed, CorruptedBytesDecodeToAnErrorOrAConsistentValue) {
  std::mt19937 rng(7);
  const Mesh mesh = gridMesh(4, Eigen::Vector3d(10.0, 20.0, 0.0), 1.0);
  const std::vector<std::string> originals = {
      encodePoseInFrame(1, "map", randomPose(rng, 100.0)),
      encodePosesInFrame(2, "map", {randomPose(rng, 100.0), randomPose(rng, 100.0)}),
      encodeFrameTransform(3, "map", "base", randomPose(rng, 100.0)),
      encodePointCloud(4, "map", randomCloud(rng, 20, Eigen::Vector3d(1e5, 1e5, 0.0), 10.0)),
      encodeTerrainSceneUpdate(5, "map", "t", mesh.vertices, mesh.triangles, mesh.colors),
  };
  std::size_t errors = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bytes = originals[static_cast<std::size_t>(trial) % originals.size()];
    std::uniform_int_distribution<std::size_t> pos(0, bytes.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    const int flips = 1 + trial % 4;
    for (int k = 0; k < flips; ++k) bytes[pos(rng)] = static_cast<char>(byte(rng));
    // Every decoder on every corrupted payload: a wrong-type payload is corrupt input too.
    auto pose = decodePoseInFrame(bytes);
    if (pose) {
      EXPECT_TRUE(pose->T_frame_pose.matrix().allFinite());
    }
    auto poses = decodePosesInFrame(bytes);
    if (poses) {
      for (const auto& T : poses->T_frame_poses) EXPECT_TRUE(T.matrix().allFinite());
    }
    auto tf = decodeFrameTransform(bytes);
    if (tf) {
      EXPECT_TRUE(tf->T_parent_child.matrix().allFinite());
    }
    auto cloud = decodePointCloud(bytes);
    if (cloud) {
      EXPECT_TRUE(cloud->cloud.validate().isOk());
    } else {
      ++errors;
    }
    auto scene = decodeSceneUpdate(bytes);
    if (scene) {
      for (const auto& e : scene->entities) {
        for (const auto& t : e.triangles) {
          for (auto v : t) EXPECT_LT(v, e.vertices.size());
        }
      }
    }
  }
  EXPECT_GT(errors, 0u);
}

}  // namespace
}  // namespace tilam::foxglove

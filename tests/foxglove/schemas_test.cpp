#include "tilam/foxglove/schemas.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace tilam::foxglove {
namespace {

namespace gp = google::protobuf;
using FD = gp::FieldDescriptor;

// The official foxglove schema, field by field (name, number, wire type, repeated, message/enum type name),
// written down here from the schema definitions and independent of our .proto files.
struct ExpectedField {
  std::string name;
  int number;
  FD::Type type;
  bool repeated;
  std::string type_name;  // for messages and enums
};

const std::map<std::string, std::vector<ExpectedField>>& officialSchemas() {
  static const std::map<std::string, std::vector<ExpectedField>> schemas = {
      {"foxglove.Color",
       {{"r", 1, FD::TYPE_DOUBLE, false, ""},
        {"g", 2, FD::TYPE_DOUBLE, false, ""},
        {"b", 3, FD::TYPE_DOUBLE, false, ""},
        {"a", 4, FD::TYPE_DOUBLE, false, ""}}},
      {"foxglove.Point3",
       {{"x", 1, FD::TYPE_DOUBLE, false, ""},
        {"y", 2, FD::TYPE_DOUBLE, false, ""},
        {"z", 3, FD::TYPE_DOUBLE, false, ""}}},
      {"foxglove.Vector3",
       {{"x", 1, FD::TYPE_DOUBLE, false, ""},
        {"y", 2, FD::TYPE_DOUBLE, false, ""},
        {"z", 3, FD::TYPE_DOUBLE, false, ""}}},
      {"foxglove.Quaternion",
       {{"x", 1, FD::TYPE_DOUBLE, false, ""},
        {"y", 2, FD::TYPE_DOUBLE, false, ""},
        {"z", 3, FD::TYPE_DOUBLE, false, ""},
        {"w", 4, FD::TYPE_DOUBLE, false, ""}}},
      {"foxglove.KeyValuePair", {{"key", 1, FD::TYPE_STRING, false, ""}, {"value", 2, FD::TYPE_STRING, false, ""}}},
      {"foxglove.Pose",
       {{"position", 1, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"orientation", 2, FD::TYPE_MESSAGE, false, "foxglove.Quaternion"}}},
      {"foxglove.PoseInFrame",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"frame_id", 2, FD::TYPE_STRING, false, ""},
        {"pose", 3, FD::TYPE_MESSAGE, false, "foxglove.Pose"}}},
      {"foxglove.PosesInFrame",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"frame_id", 2, FD::TYPE_STRING, false, ""},
        {"poses", 3, FD::TYPE_MESSAGE, true, "foxglove.Pose"}}},
      {"foxglove.FrameTransform",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"parent_frame_id", 2, FD::TYPE_STRING, false, ""},
        {"child_frame_id", 3, FD::TYPE_STRING, false, ""},
        {"translation", 4, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"rotation", 5, FD::TYPE_MESSAGE, false, "foxglove.Quaternion"}}},
      {"foxglove.PackedElementField",
       {{"name", 1, FD::TYPE_STRING, false, ""},
        {"offset", 2, FD::TYPE_FIXED32, false, ""},
        {"type", 3, FD::TYPE_ENUM, false, "foxglove.PackedElementField.NumericType"}}},
      {"foxglove.PointCloud",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"frame_id", 2, FD::TYPE_STRING, false, ""},
        {"pose", 3, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"point_stride", 4, FD::TYPE_FIXED32, false, ""},
        {"fields", 5, FD::TYPE_MESSAGE, true, "foxglove.PackedElementField"},
        {"data", 6, FD::TYPE_BYTES, false, ""}}},
      {"foxglove.SceneEntityDeletion",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"type", 2, FD::TYPE_ENUM, false, "foxglove.SceneEntityDeletion.Type"},
        {"id", 3, FD::TYPE_STRING, false, ""}}},
      {"foxglove.ArrowPrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"shaft_length", 2, FD::TYPE_DOUBLE, false, ""},
        {"shaft_diameter", 3, FD::TYPE_DOUBLE, false, ""},
        {"head_length", 4, FD::TYPE_DOUBLE, false, ""},
        {"head_diameter", 5, FD::TYPE_DOUBLE, false, ""},
        {"color", 6, FD::TYPE_MESSAGE, false, "foxglove.Color"}}},
      {"foxglove.CubePrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"size", 2, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"color", 3, FD::TYPE_MESSAGE, false, "foxglove.Color"}}},
      {"foxglove.SpherePrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"size", 2, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"color", 3, FD::TYPE_MESSAGE, false, "foxglove.Color"}}},
      {"foxglove.CylinderPrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"size", 2, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"bottom_scale", 3, FD::TYPE_DOUBLE, false, ""},
        {"top_scale", 4, FD::TYPE_DOUBLE, false, ""},
        {"color", 5, FD::TYPE_MESSAGE, false, "foxglove.Color"}}},
      {"foxglove.LinePrimitive",
       {{"type", 1, FD::TYPE_ENUM, false, "foxglove.LinePrimitive.Type"},
        {"pose", 2, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"thickness", 3, FD::TYPE_DOUBLE, false, ""},
        {"scale_invariant", 4, FD::TYPE_BOOL, false, ""},
        {"points", 5, FD::TYPE_MESSAGE, true, "foxglove.Point3"},
        {"color", 6, FD::TYPE_MESSAGE, false, "foxglove.Color"},
        {"colors", 7, FD::TYPE_MESSAGE, true, "foxglove.Color"},
        {"indices", 8, FD::TYPE_FIXED32, true, ""}}},
      {"foxglove.TriangleListPrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"points", 2, FD::TYPE_MESSAGE, true, "foxglove.Point3"},
        {"color", 3, FD::TYPE_MESSAGE, false, "foxglove.Color"},
        {"colors", 4, FD::TYPE_MESSAGE, true, "foxglove.Color"},
        {"indices", 5, FD::TYPE_FIXED32, true, ""}}},
      {"foxglove.TextPrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"billboard", 2, FD::TYPE_BOOL, false, ""},
        {"font_size", 3, FD::TYPE_DOUBLE, false, ""},
        {"scale_invariant", 4, FD::TYPE_BOOL, false, ""},
        {"color", 5, FD::TYPE_MESSAGE, false, "foxglove.Color"},
        {"text", 6, FD::TYPE_STRING, false, ""}}},
      {"foxglove.ModelPrimitive",
       {{"pose", 1, FD::TYPE_MESSAGE, false, "foxglove.Pose"},
        {"scale", 2, FD::TYPE_MESSAGE, false, "foxglove.Vector3"},
        {"color", 3, FD::TYPE_MESSAGE, false, "foxglove.Color"},
        {"override_color", 4, FD::TYPE_BOOL, false, ""},
        {"url", 5, FD::TYPE_STRING, false, ""},
        {"media_type", 6, FD::TYPE_STRING, false, ""},
        {"data", 7, FD::TYPE_BYTES, false, ""}}},
      {"foxglove.SceneEntity",
       {{"timestamp", 1, FD::TYPE_MESSAGE, false, "google.protobuf.Timestamp"},
        {"frame_id", 2, FD::TYPE_STRING, false, ""},
        {"id", 3, FD::TYPE_STRING, false, ""},
        {"lifetime", 4, FD::TYPE_MESSAGE, false, "google.protobuf.Duration"},
        {"frame_locked", 5, FD::TYPE_BOOL, false, ""},
        {"metadata", 6, FD::TYPE_MESSAGE, true, "foxglove.KeyValuePair"},
        {"arrows", 7, FD::TYPE_MESSAGE, true, "foxglove.ArrowPrimitive"},
        {"cubes", 8, FD::TYPE_MESSAGE, true, "foxglove.CubePrimitive"},
        {"spheres", 9, FD::TYPE_MESSAGE, true, "foxglove.SpherePrimitive"},
        {"cylinders", 10, FD::TYPE_MESSAGE, true, "foxglove.CylinderPrimitive"},
        {"lines", 11, FD::TYPE_MESSAGE, true, "foxglove.LinePrimitive"},
        {"triangles", 12, FD::TYPE_MESSAGE, true, "foxglove.TriangleListPrimitive"},
        {"texts", 13, FD::TYPE_MESSAGE, true, "foxglove.TextPrimitive"},
        {"models", 14, FD::TYPE_MESSAGE, true, "foxglove.ModelPrimitive"}}},
      {"foxglove.SceneUpdate",
       {{"deletions", 1, FD::TYPE_MESSAGE, true, "foxglove.SceneEntityDeletion"},
        {"entities", 2, FD::TYPE_MESSAGE, true, "foxglove.SceneEntity"}}},
  };
  return schemas;
}

// The enums' official values.
const std::map<std::string, std::vector<std::pair<std::string, int>>>& officialEnums() {
  static const std::map<std::string, std::vector<std::pair<std::string, int>>> enums = {
      {"foxglove.PackedElementField.NumericType",
       {{"UNKNOWN", 0},
        {"UINT8", 1},
        {"INT8", 2},
        {"UINT16", 3},
        {"INT16", 4},
        {"UINT32", 5},
        {"INT32", 6},
        {"FLOAT32", 7},
        {"FLOAT64", 8}}},
      {"foxglove.SceneEntityDeletion.Type", {{"MATCHING_ID", 0}, {"ALL", 1}}},
      {"foxglove.LinePrimitive.Type", {{"LINE_STRIP", 0}, {"LINE_LOOP", 1}, {"LINE_LIST", 2}}},
  };
  return enums;
}

// Builds the set's files, in their order, into a fresh pool that knows nothing else (no generated pool behind
// it), so every import must be in the set before its importer.
std::unique_ptr<gp::DescriptorPool> buildPool(const std::string& bytes, gp::FileDescriptorSet& set) {
  if (!set.ParseFromString(bytes)) {
    ADD_FAILURE() << "the FileDescriptorSet does not parse";
    return nullptr;
  }
  auto pool = std::make_unique<gp::DescriptorPool>();
  for (const auto& file : set.file()) {
    if (pool->BuildFile(file) == nullptr) {
      ADD_FAILURE() << file.name() << " does not build (an import missing or after it?)";
      return nullptr;
    }
  }
  return pool;
}

void expectOfficialFields(const gp::Descriptor* message, const std::vector<ExpectedField>& expected) {
  ASSERT_NE(message, nullptr);
  EXPECT_EQ(message->field_count(), static_cast<int>(expected.size())) << message->full_name();
  for (const auto& e : expected) {
    const FD* f = message->FindFieldByName(e.name);
    ASSERT_NE(f, nullptr) << message->full_name() << " has no field '" << e.name << "'";
    EXPECT_EQ(f->number(), e.number) << message->full_name() << "." << e.name;
    EXPECT_EQ(f->type(), e.type) << message->full_name() << "." << e.name;
    EXPECT_EQ(f->is_repeated(), e.repeated) << message->full_name() << "." << e.name;
    if (f->type() == FD::TYPE_MESSAGE) {
      EXPECT_EQ(f->message_type()->full_name(), e.type_name) << e.name;
    }
    if (f->type() == FD::TYPE_ENUM) {
      EXPECT_EQ(f->enum_type()->full_name(), e.type_name) << e.name;
    }
  }
}

TEST(FoxgloveSchemas, NamesTheFiveTopLevelMessages) {
  const std::set<std::string> names(schemaNames().begin(), schemaNames().end());
  EXPECT_EQ(names, (std::set<std::string>{"foxglove.PoseInFrame", "foxglove.PosesInFrame", "foxglove.FrameTransform",
                                          "foxglove.PointCloud", "foxglove.SceneUpdate"}));
}

TEST(FoxgloveSchemas, EverySetBuildsInAnEmptyPoolInItsOwnOrder) {
  for (const auto& name : schemaNames()) {
    SCOPED_TRACE(name);
    auto bytes = fileDescriptorSet(name);
    ASSERT_TRUE(bytes) << bytes.message();
    gp::FileDescriptorSet set;
    auto pool = buildPool(*bytes, set);
    ASSERT_NE(pool, nullptr);
    EXPECT_NE(pool->FindMessageTypeByName(name), nullptr);
    std::set<std::string> files;
    for (const auto& f : set.file()) EXPECT_TRUE(files.insert(f.name()).second) << f.name() << " twice";
    EXPECT_EQ(files.count("google/protobuf/timestamp.proto"), 1u);
  }
}

TEST(FoxgloveSchemas, EveryMessageReachableHasTheOfficialFields) {
  std::set<std::string> seen;
  for (const auto& name : schemaNames()) {
    auto bytes = fileDescriptorSet(name);
    ASSERT_TRUE(bytes) << bytes.message();
    gp::FileDescriptorSet set;
    auto pool = buildPool(*bytes, set);
    ASSERT_NE(pool, nullptr);
    for (const auto& file : set.file()) {
      if (file.package() != "foxglove") continue;
      EXPECT_EQ(file.syntax(), "proto3") << file.name();
      for (const auto& m : file.message_type()) {
        const std::string full = "foxglove." + m.name();
        const auto it = officialSchemas().find(full);
        ASSERT_NE(it, officialSchemas().end()) << full << " is not a message of the official schema list";
        SCOPED_TRACE(full);
        expectOfficialFields(pool->FindMessageTypeByName(full), it->second);
        seen.insert(full);
      }
    }
    for (const auto& [enum_name, values] : officialEnums()) {
      const gp::EnumDescriptor* e = pool->FindEnumTypeByName(enum_name);
      if (e == nullptr) continue;
      EXPECT_EQ(e->value_count(), static_cast<int>(values.size())) << enum_name;
      for (const auto& [value_name, number] : values) {
        const gp::EnumValueDescriptor* v = e->FindValueByName(value_name);
        ASSERT_NE(v, nullptr) << enum_name << "." << value_name;
        EXPECT_EQ(v->number(), number) << enum_name << "." << value_name;
      }
    }
  }
  // SceneUpdate pulls in every primitive, so all 22 official messages are covered.
  EXPECT_EQ(seen.size(), officialSchemas().size());
}

TEST(FoxgloveSchemas, SceneUpdateSetHoldsDurationAndEveryPrimitiveFile) {
  auto bytes = fileDescriptorSet("foxglove.SceneUpdate");
  ASSERT_TRUE(bytes) << bytes.message();
  gp::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(*bytes));
  std::vector<std::string> order;
  for (const auto& f : set.file()) order.push_back(f.name());
  EXPECT_EQ(order.back(), "foxglove/SceneUpdate.proto");
  for (const char* file :
       {"google/protobuf/duration.proto", "foxglove/ArrowPrimitive.proto", "foxglove/CubePrimitive.proto",
        "foxglove/SpherePrimitive.proto", "foxglove/CylinderPrimitive.proto", "foxglove/LinePrimitive.proto",
        "foxglove/TriangleListPrimitive.proto", "foxglove/TextPrimitive.proto", "foxglove/ModelPrimitive.proto",
        "foxglove/KeyValuePair.proto"}) {
    EXPECT_NE(std::find(order.begin(), order.end(), file), order.end()) << file;
  }
}

TEST(FoxgloveSchemas, UnknownNameIsAnErrorNamingIt) {
  auto bytes = fileDescriptorSet("foxglove.Nope");
  ASSERT_FALSE(bytes);
  EXPECT_NE(bytes.message().find("foxglove.Nope"), std::string::npos) << bytes.message();
  EXPECT_FALSE(fileDescriptorSet("PoseInFrame")) << "the package prefix is part of the name";
}

}  // namespace
}  // namespace tilam::foxglove

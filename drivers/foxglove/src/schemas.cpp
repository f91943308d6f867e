#include "tilam/foxglove/schemas.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <set>

#include "foxglove/FrameTransform.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/PosesInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace tilam::foxglove {
namespace {

namespace gp = google::protobuf;

// Naming each generated class here also keeps its object file (and its descriptor registration) in the
// link of a static library.
struct Schema {
  const char* name;
  const gp::Descriptor* (*descriptor)();
};
const Schema kSchemas[] = {
    {"foxglove.PoseInFrame", &::foxglove::PoseInFrame::descriptor},
    {"foxglove.PosesInFrame", &::foxglove::PosesInFrame::descriptor},
    {"foxglove.FrameTransform", &::foxglove::FrameTransform::descriptor},
    {"foxglove.PointCloud", &::foxglove::PointCloud::descriptor},
    {"foxglove.SceneUpdate", &::foxglove::SceneUpdate::descriptor},
};

// Depth-first, imports before the importer, each file once: the order DescriptorPool::BuildFile needs.
void addWithImports(const gp::FileDescriptor* file, std::set<const gp::FileDescriptor*>& added,
                    gp::FileDescriptorSet& set) {
  if (!added.insert(file).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) addWithImports(file->dependency(i), added, set);
  file->CopyTo(set.add_file());
}

}  // namespace

const std::vector<std::string>& schemaNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& s : kSchemas) out.emplace_back(s.name);
    return out;
  }();
  return names;
}

Result<std::string> fileDescriptorSet(std::string_view schema_name) {
  for (const auto& s : kSchemas) {
    if (schema_name != s.name) continue;
    gp::FileDescriptorSet set;
    std::set<const gp::FileDescriptor*> added;
    addWithImports(s.descriptor()->file(), added, set);
    return set.SerializeAsString();
  }
  std::string known;
  for (const auto& s : kSchemas) known += (known.empty() ? "" : ", ") + std::string(s.name);
  return Error("fileDescriptorSet: unknown schema '" + std::string(schema_name) + "' (known: " + known + ")");
}

}  // namespace tilam::foxglove

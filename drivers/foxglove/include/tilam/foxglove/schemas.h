#pragma once
// The foxglove.* protobuf schemas as the Foxglove WebSocket protocol advertises them: a channel with
// encoding "protobuf" carries its schema as a binary google.protobuf.FileDescriptorSet (base64 is the
// transport's business).

#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/result.h"

namespace tilam::foxglove {

/// The fully qualified names of the top-level messages this library encodes ("foxglove.PoseInFrame",
/// "foxglove.PosesInFrame", "foxglove.FrameTransform", "foxglove.PointCloud", "foxglove.SceneUpdate").
const std::vector<std::string>& schemaNames();

/// The serialized FileDescriptorSet for `schema_name` (e.g. "foxglove.PoseInFrame"): the file that defines
/// it and every file it imports transitively (google/protobuf/timestamp.proto included), each after its
/// imports, so a DescriptorPool can build them in order. Unknown name -> Error naming it. Thread-safe.
Result<std::string> fileDescriptorSet(std::string_view schema_name);

}  // namespace tilam::foxglove

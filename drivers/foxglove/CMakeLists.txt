# tilam::foxglove -- foxglove.* protobuf payloads (poses, transforms, point clouds, scene updates) and their
# schemas as binary FileDescriptorSets, for the Foxglove WebSocket stream. Protobuf stays behind this target:
# the public headers use Eigen and core types only.
find_package(Protobuf REQUIRED)

# The .proto files import each other as "foxglove/<Name>.proto", so proto/ is the import root; the generated
# code lands in the build tree under the same relative paths.
set(tilam_foxglove_protos
  ArrowPrimitive Color CubePrimitive CylinderPrimitive FrameTransform KeyValuePair LinePrimitive
  ModelPrimitive PackedElementField Point3 PointCloud Pose PoseInFrame PosesInFrame Quaternion SceneEntity
  SceneEntityDeletion SceneUpdate SpherePrimitive TextPrimitive TriangleListPrimitive Vector3)
set(tilam_foxglove_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(tilam_foxglove_proto_files)
set(tilam_foxglove_gen_sources)
foreach(name IN LISTS tilam_foxglove_protos)
  list(APPEND tilam_foxglove_proto_files foxglove/${name}.proto)
  list(APPEND tilam_foxglove_gen_sources ${tilam_foxglove_gen_dir}/foxglove/${name}.pb.cc
                                         ${tilam_foxglove_gen_dir}/foxglove/${name}.pb.h)
endforeach()
list(TRANSFORM tilam_foxglove_proto_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/proto/ OUTPUT_VARIABLE
     tilam_foxglove_proto_paths)
add_custom_command(
  OUTPUT ${tilam_foxglove_gen_sources}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${tilam_foxglove_gen_dir}
  COMMAND protobuf::protoc --cpp_out=${tilam_foxglove_gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto
          -I ${Protobuf_INCLUDE_DIRS} ${tilam_foxglove_proto_files}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/proto
  DEPENDS ${tilam_foxglove_proto_paths} protobuf::protoc
  COMMENT "protoc: foxglove.* schemas"
  VERBATIM)

tilam_library(foxglove SOURCES
  src/messages.cpp
  src/schemas.cpp
  ${tilam_foxglove_gen_sources}
)
target_include_directories(tilam_foxglove SYSTEM PRIVATE ${tilam_foxglove_gen_dir})
target_link_libraries(tilam_foxglove PUBLIC tilam::core PRIVATE protobuf::libprotobuf)

# tilam::io -- file formats and the session store. PCL is a private dependency: its headers stay in .cpp files
# (today only pcd.cpp, for PCL's LZF decompressor).
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
# OpenCV (private) encodes the terrain images: PNGs (terrain_store.cpp), the height TIFF (terrain_export.cpp).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

tilam_library(io SOURCES
  src/atomic_file.cpp
  src/cloud_readers.cpp
  src/cloud_text.cpp
  src/csv_logs.cpp
  src/json_document.cpp
  src/pcd.cpp
  src/ply.cpp
  src/pose_lines.cpp
  src/results_store.cpp
  src/session_manifest.cpp
  src/session_store.cpp
  src/terrain_export.cpp
  src/terrain_store.cpp
  src/text.cpp
  src/trajectory_export.cpp
  src/transform_file.cpp
  src/tum.cpp
)
target_link_libraries(tilam_io
  PUBLIC tilam::core
  PRIVATE nlohmann_json::nlohmann_json ${PCL_LIBRARIES} opencv_core opencv_imgcodecs)
target_include_directories(tilam_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(tilam_io PRIVATE ${PCL_DEFINITIONS})

# tilam::io -- file formats and the session store. Its dependencies are private and small, so that `tilam`
# starts fast: liblzf expands binary_compressed PCD files (pcd.cpp), libpng and libtiff encode the terrain
# images (terrain_image.cpp) and the study's heat maps, FreeType draws the heat maps' text (heatmap_image.cpp),
# nlohmann-json reads and writes the JSON files.
find_package(liblzf 3.6 REQUIRED)
find_package(PNG 1.6 REQUIRED)
find_package(TIFF 4.5 REQUIRED)
find_package(Freetype 2.12 REQUIRED)

set(io_sources
  src/atomic_file.cpp
  src/cloud_readers.cpp
  src/cloud_text.cpp
  src/csv_logs.cpp
  src/heatmap_image.cpp
  src/json_document.cpp
  src/pcd.cpp
  src/ply.cpp
  src/pose_lines.cpp
  src/results_store.cpp
  src/session_manifest.cpp
  src/session_recorder.cpp
  src/session_store.cpp
  src/terrain_export.cpp
  src/terrain_image.cpp
  src/terrain_store.cpp
  src/text.cpp
  src/trajectory_export.cpp
  src/transform_file.cpp
  src/tum.cpp
)
if(TILAM_FUZZ)
  set(io_sources ${TILAM_FUZZ_IO_SOURCES})  # what the fuzzed readers link (tests/fuzz/FuzzFlags.cmake)
endif()
tilam_library(io SOURCES ${io_sources})
target_link_libraries(tilam_io
  PUBLIC tilam::core
  PRIVATE nlohmann_json::nlohmann_json liblzf::liblzf PNG::PNG TIFF::TIFF Freetype::Freetype)

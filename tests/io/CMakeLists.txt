tilam_add_test(io_tests
  SOURCES
    atomic_file_test.cpp
    cloud_readers_pcl_test.cpp
    cloud_readers_test.cpp
    csv_logs_test.cpp
    fuzz_regression_test.cpp
    pcd_pcl_test.cpp
    pcd_test.cpp
    session_recorder_test.cpp
    session_store_test.cpp
    terrain_export_test.cpp
    terrain_store_test.cpp
    trajectory_export_test.cpp
    transform_file_test.cpp
    tum_test.cpp
  LIBS tilam::io
  LABELS io)

# pcd_pcl_test.cpp and cloud_readers_pcl_test.cpp use PCL as the oracle of our PCD and PLY codecs (PCL stays
# out of io's public headers).
target_link_libraries(io_tests PRIVATE tilam::pcl)

# terrain_store_test.cpp and terrain_export_test.cpp read the terrain images with OpenCV (an independent
# decoder of the PNGs and the TIFF that io writes with libpng and libtiff), the JSON with nlohmann-json.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_include_directories(io_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(io_tests PRIVATE opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)

# The study's heat maps (heatmap_image.h), read back with libpng; no PCL or OpenCV, so it builds fast.
find_package(PNG 1.6 REQUIRED)
tilam_add_test(heatmap_tests
  SOURCES heatmap_image_test.cpp
  LIBS tilam::io PNG::PNG
  LABELS io)

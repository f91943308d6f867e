# Executables: thin wiring over the libraries.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tilam/app/version.h @ONLY)

add_library(tilam_app_common INTERFACE)
target_include_directories(tilam_app_common INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated
                                                      ${CMAKE_CURRENT_SOURCE_DIR})

# The peers of `tilam bench registration`: PCL's ICP and GICP, kept in their own library so that PCL's
# headers and definitions reach only pcl_peers.cpp.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters registration)
add_library(tilam_bench_pcl STATIC cli/bench/pcl_peers.cpp)
tilam_target_defaults(tilam_bench_pcl)
target_include_directories(tilam_bench_pcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(tilam_bench_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(tilam_bench_pcl PRIVATE ${PCL_DEFINITIONS})
# GCC 12 reports a false -Warray-bounds inside PCL's GICP templates (Eigen float SSE loads in xmmintrin.h).
target_compile_options(tilam_bench_pcl PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)
target_link_libraries(tilam_bench_pcl PUBLIC tilam::core PRIVATE ${PCL_LIBRARIES})

# tilam: the command line (batch parity with the GUI).
add_executable(tilam
  cli/main.cpp
  cli/bench/ground_bench.cpp
  cli/bench/registration_bench.cpp
  cli/bench/registration_cases.cpp
  cli/bench_command.cpp
  cli/console.cpp
  cli/export_command.cpp
  cli/ground_command.cpp
  cli/info_command.cpp
  cli/merge_command.cpp
  cli/process_command.cpp
  cli/registration_json.cpp
  cli/simulate_command.cpp
)
tilam_target_defaults(tilam)
target_compile_definitions(tilam PRIVATE TILAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(tilam PRIVATE tilam::drivers tilam_bench_pcl tilam_app_common CLI11::CLI11
                                    nlohmann_json::nlohmann_json TBB::tbb)

# tilam-inspector: the desktop application.
add_executable(tilam-inspector inspector/main.cpp inspector/render_bench.cpp)
tilam_target_defaults(tilam-inspector)
target_link_libraries(tilam-inspector PRIVATE tilam::widgets tilam_app_common CLI11::CLI11
                                              nlohmann_json::nlohmann_json)

install(TARGETS tilam tilam-inspector RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS cli/bench/open3d_registration.py DESTINATION ${CMAKE_INSTALL_DATADIR}/tilam)

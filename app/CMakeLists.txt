# Executables: thin wiring over the libraries. Each links exactly the layers it includes
# (tests/core/check_link_graph.cmake checks it).
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tilam/app/version.h @ONLY)
# The source revision, refreshed at every build (cmake/SourceRevision.cmake).
add_custom_target(tilam_source_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/tilam/app/source_revision.h
          -P ${PROJECT_SOURCE_DIR}/cmake/SourceRevision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/tilam/app/source_revision.h
  COMMENT "Source revision")

add_library(tilam_app_common INTERFACE)
target_include_directories(tilam_app_common INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated
                                                      ${CMAKE_CURRENT_SOURCE_DIR})

# What the command-line executables share: exit codes, the command-line runner and the progress bar,
# registration results as JSON.
add_library(tilam_cli_common STATIC cli/console.cpp cli/registration_json.cpp)
tilam_target_defaults(tilam_cli_common)
target_link_libraries(tilam_cli_common PUBLIC tilam::core tilam_app_common CLI11::CLI11 nlohmann_json::nlohmann_json)

# The options of a capture from the robot's devices, shared by tilam capture and tilam-robot.
add_library(tilam_capture_cli STATIC cli/capture_options.cpp)
tilam_target_defaults(tilam_capture_cli)
target_link_libraries(tilam_capture_cli PUBLIC tilam::capture tilam::drivers tilam::serial tilam_app_common CLI11::CLI11)

# tilam: the command line (batch parity with the GUI). No PCL, no VTK, no Qt GUI (QtCore only, for the serial
# ports of tilam::serial): it starts in milliseconds.
add_executable(tilam
  cli/main.cpp
  cli/bench/ground_bench.cpp
  cli/bench/peers.cpp
  cli/bench_command.cpp
  cli/capture_command.cpp
  cli/device_commands.cpp
  cli/export_command.cpp
  cli/ground_command.cpp
  cli/info_command.cpp
  cli/merge_command.cpp
  cli/pipeline_options.cpp
  cli/process_command.cpp
  cli/process_memory.cpp
  cli/simulate_command.cpp
  cli/study_command.cpp
)
tilam_target_defaults(tilam)
add_dependencies(tilam tilam_source_revision)
target_link_libraries(tilam PRIVATE tilam::core tilam::io tilam::drivers tilam::serial tilam::emulate tilam::capture
                                    tilam_cli_common tilam_capture_cli
                                    CLI11::CLI11 TBB::tbb)

# tilam-bench-peers: the benchmarks whose peers need PCL (and Open3D's Python package), run by
# `tilam bench registration` and `tilam bench startup`. Installed in libexec, beside tilam in the build tree.
add_executable(tilam-bench-peers
  bench_peers/main.cpp
  bench_peers/pcl_peers.cpp
  bench_peers/registration_bench.cpp
  bench_peers/registration_cases.cpp
)
tilam_target_defaults(tilam-bench-peers)
# GCC 12 reports a false -Warray-bounds inside PCL's GICP templates (Eigen float SSE loads in xmmintrin.h).
set_source_files_properties(bench_peers/pcl_peers.cpp PROPERTIES COMPILE_OPTIONS
                            "$<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>")
target_link_libraries(tilam-bench-peers PRIVATE tilam::core tilam::io tilam::drivers tilam_cli_common tilam::pcl
                                                CLI11::CLI11)
configure_file(bench_peers/open3d_registration.py ${CMAKE_CURRENT_BINARY_DIR}/open3d_registration.py COPYONLY)

# tilam-inspector: the desktop application.
add_executable(tilam-inspector inspector/main.cpp inspector/render_bench.cpp inspector/timed_application.cpp)
tilam_target_defaults(tilam-inspector)
target_link_libraries(tilam-inspector PRIVATE tilam::io tilam::inspector tilam::live tilam::widgets tilam_app_common CLI11::CLI11
                                              nlohmann_json::nlohmann_json VTK::GUISupportQt)

install(TARGETS tilam tilam-inspector RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS tilam-bench-peers RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/tilam)
install(PROGRAMS bench_peers/open3d_registration.py DESTINATION ${CMAKE_INSTALL_DATADIR}/tilam)


# tilam-robot: the robot-side daemon (simulator or drivers -> pipeline -> recording + live server). No Qt GUI
# (QtCore only, for the serial ports), no VTK.
# Its live channels and services (robot/live_publisher.h, robot/robot_services.h) are a library of their own, so
# that the live tests check the schemas and messages the robot advertises and sends (tests/live).
add_library(tilam_robot_live STATIC robot/live_publisher.cpp robot/robot_services.cpp)
tilam_target_defaults(tilam_robot_live)
target_link_libraries(tilam_robot_live PUBLIC tilam::core tilam::io tilam::live tilam::foxglove tilam::inspector
                                              tilam_app_common nlohmann_json::nlohmann_json)
add_executable(tilam-robot robot/main.cpp)
tilam_target_defaults(tilam-robot)
target_link_libraries(tilam-robot PRIVATE tilam_robot_live tilam::core tilam::io tilam::drivers tilam::live
                                          tilam::foxglove tilam::inspector tilam::capture tilam::emulate
                                          tilam_cli_common tilam_capture_cli CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS tilam-robot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

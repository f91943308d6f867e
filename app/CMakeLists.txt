# Executables: thin wiring over the libraries.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tilam/app/version.h @ONLY)

add_library(tilam_app_common INTERFACE)
target_include_directories(tilam_app_common INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated
                                                      ${CMAKE_CURRENT_SOURCE_DIR})

# tilam: the command line (batch parity with the GUI).
add_executable(tilam
  cli/main.cpp
  cli/bench_command.cpp
  cli/console.cpp
  cli/info_command.cpp
  cli/simulate_command.cpp
)
tilam_target_defaults(tilam)
target_link_libraries(tilam PRIVATE tilam::drivers tilam_app_common CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)

# tilam-inspector: the desktop application.
add_executable(tilam-inspector inspector/main.cpp)
tilam_target_defaults(tilam-inspector)
target_link_libraries(tilam-inspector PRIVATE tilam::widgets tilam_app_common CLI11::CLI11)

install(TARGETS tilam tilam-inspector RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

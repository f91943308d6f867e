# End-to-end tests of the command line: they run the installed-layout binaries as a user would.
tilam_add_test(app_tests
  SOURCES capture_cli_test.cpp cli_test.cpp
  LIBS tilam::io nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(app_tests PRIVATE TILAM_CLI="$<TARGET_FILE:tilam>")
add_dependencies(app_tests tilam tilam-bench-peers)

# tilam-inspector's screenshot mode, end to end: it renders, so it needs an X display (xvfb-run).
tilam_add_test(inspector_cli_tests
  SOURCES inspector_cli_test.cpp
  LIBS tilam::io Qt5::Gui
  LABELS app)
target_compile_definitions(inspector_cli_tests PRIVATE TILAM_INSPECTOR="$<TARGET_FILE:tilam-inspector>"
                                                       TILAM_CLI="$<TARGET_FILE:tilam>")
add_dependencies(inspector_cli_tests tilam-inspector tilam)

# tilam study: its statistics (app/cli/study_stats.h, header-only) and the command on a small grid.
find_package(PNG 1.6 REQUIRED)
tilam_add_test(study_tests
  SOURCES study_test.cpp
  LIBS tilam::io PNG::PNG nlohmann_json::nlohmann_json
  LABELS app)
target_include_directories(study_tests PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_compile_definitions(study_tests PRIVATE TILAM_CLI="$<TARGET_FILE:tilam>")
add_dependencies(study_tests tilam)

# End-to-end tests of the command line: they run the installed-layout binaries as a user would.
tilam_add_test(app_tests
  SOURCES cli_test.cpp
  LIBS tilam::io nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(app_tests PRIVATE TILAM_CLI="$<TARGET_FILE:tilam>")
add_dependencies(app_tests tilam)

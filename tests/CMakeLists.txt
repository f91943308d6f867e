find_package(GTest REQUIRED)
include(GoogleTest)

# tilam_add_test(<name> SOURCES ... LIBS ... [LABELS ...]): one GoogleTest executable per area, each case
# registered with CTest. Tests read the repository's own real data (tests/data, TILAM_TEST_DATA_DIR) and write below their build dir.
function(tilam_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  tilam_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TILAM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    TILAM_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/${name}-output")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(drivers)
add_subdirectory(foxglove)
add_subdirectory(live)
add_subdirectory(widgets)
add_subdirectory(app)

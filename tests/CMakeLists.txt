find_package(GTest REQUIRED)
include(GoogleTest)

# How GoogleTest prints a skipped case: CTest reports a case whose output matches as skipped, not passed.
set(TILAM_GTEST_SKIPPED "\\[  SKIPPED \\]")

# tilam_test_definitions(<target>): where a test finds its inputs and puts its outputs.
function(tilam_test_definitions target)
  target_compile_definitions(${target} PRIVATE
    TILAM_DEVICE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    TILAM_DEFAULT_TEST_DATA_DIR="${TILAM_TEST_DATA_DIR}"
    TILAM_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/${target}-output")
endfunction()

# tilam_add_test(<name> SOURCES ... LIBS ... [LABELS ...]): one GoogleTest executable per area, each case
# registered with CTest (a GTEST_SKIP is reported as skipped). Tests read the vendors' documented bytes from
# tests/data (TILAM_DEVICE_EXAMPLES_DIR), the real third-party data from outside the repository (real_data.h,
# TILAM_DEFAULT_TEST_DATA_DIR), and write below their build dir.
function(tilam_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  tilam_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  tilam_test_definitions(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${ARG_LABELS}" SKIP_REGULAR_EXPRESSION "${TILAM_GTEST_SKIPPED}")
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(drivers)
add_subdirectory(foxglove)
add_subdirectory(live)
add_subdirectory(widgets)
add_subdirectory(app)
add_subdirectory(packaging)

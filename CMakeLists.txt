cmake_minimum_required(VERSION 3.22)
# C is needed: PCL's config pulls VTK's, whose MPI component checks the C compiler.
project(tilam VERSION 0.1.0 DESCRIPTION "Terrain-inclination-aided 3D localization and mapping" LANGUAGES C CXX)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(TilamTargets)
include(GNUInstallDirs)

option(TILAM_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(TILAM_BUILD_TESTS "Build the test suite" ON)
option(TILAM_FUZZ "Build only core, io and the libFuzzer targets of tests/fuzz (clang, sanitizers)" OFF)
# The real third-party data the tests and benchmarks read (README "Test data"): never in the repository. The
# environment variable of the same name overrides it at run time.
if(DEFINED ENV{TILAM_TEST_DATA_DIR} AND NOT "$ENV{TILAM_TEST_DATA_DIR}" STREQUAL "")
  set(tilam_default_test_data "$ENV{TILAM_TEST_DATA_DIR}")
else()
  get_filename_component(tilam_default_test_data "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" ABSOLUTE)
endif()
set(TILAM_TEST_DATA_DIR "${tilam_default_test_data}" CACHE PATH
    "Directory of the real test data (default: ../shared/data beside the source root)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)

if(TILAM_FUZZ)
  include(tests/fuzz/FuzzFlags.cmake)  # before core and io: they are instrumented too
  add_subdirectory(core)
  add_subdirectory(io)
  add_subdirectory(tests/fuzz)
  return()
endif()

# Qt: only the modules something uses (SerialPort: the device transports of drivers/serial).
find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets Charts SerialPort)
# VTK: the inspector's views (widgets, privately) and the two places that set VTK's OpenGL surface format.
set(TILAM_VTK_COMPONENTS CommonCore CommonDataModel FiltersCore GUISupportQt InteractionStyle IOImage RenderingCore
                         RenderingOpenGL2 RenderingFreeType RenderingAnnotation)
find_package(VTK 9.1 REQUIRED COMPONENTS ${TILAM_VTK_COMPONENTS})
list(TRANSFORM TILAM_VTK_COMPONENTS PREPEND "VTK::" OUTPUT_VARIABLE TILAM_VTK_MODULES)
include(TilamPcl)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(drivers)
add_subdirectory(widgets)
add_subdirectory(app)
add_subdirectory(resources)

if(TILAM_BUILD_TESTS)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  enable_testing()
  add_subdirectory(tests)
endif()

include(TilamPackaging)

find_program(CLANG_FORMAT_EXECUTABLE NAMES clang-format clang-format-14)
if(CLANG_FORMAT_EXECUTABLE)
  add_custom_target(format-check
    COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DCLANG_FORMAT=${CLANG_FORMAT_EXECUTABLE}
            -P ${PROJECT_SOURCE_DIR}/cmake/FormatCheck.cmake
    COMMENT "Checking C++ formatting against .clang-format")
endif()

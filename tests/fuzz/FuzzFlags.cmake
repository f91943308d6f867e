# Compiler flags of the fuzz build (TILAM_FUZZ=ON, see tests/fuzz/CMakeLists.txt): everything compiled after this
# is instrumented for libFuzzer's coverage, AddressSanitizer (with leak checks) and UndefinedBehaviorSanitizer,
# and undefined behaviour aborts instead of printing and going on, so that the fuzzer counts it as a crash.
# libstdc++'s assertions catch out-of-range operator[] and empty optional access; NDEBUG stays unset so that
# Eigen's and our own asserts stay active. Included by the top-level CMakeLists.txt before core and io.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TILAM_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14 "
                      "-DCMAKE_C_COMPILER=clang-14 (packaging/fuzz.sh does)")
endif()
set(TILAM_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link ${TILAM_SANITIZERS}
                    -D_GLIBCXX_ASSERTIONS)
add_link_options(${TILAM_SANITIZERS})

# The fuzz build compiles only the sources of core and io that the fuzzed readers link (their objects' closure
# from parseScanPcd, parsePointCloud, parseUosPose, parseSessionManifest/formatSessionManifest,
# parseTerrainModel, parseTransform/formatTransform): the pipeline, registration, EKF and the other writers are
# not fuzzed and would only cost build time. A reader that comes to need another source fails to link here;
# add that source to its list.
set(TILAM_FUZZ_CORE_SOURCES
  src/format.cpp
  src/point_cloud.cpp
  src/robot.cpp
  src/rotation.cpp
  src/scan.cpp
  src/session.cpp
  src/terrain/local_fit.cpp
  src/terrain/paper_terrain_model.cpp
  src/terrain/surface_terrain_model.cpp
  src/trajectory.cpp
)
set(TILAM_FUZZ_IO_SOURCES
  src/atomic_file.cpp
  src/cloud_readers.cpp
  src/cloud_text.cpp
  src/json_document.cpp
  src/pcd.cpp
  src/ply.cpp
  src/session_manifest.cpp
  src/terrain_image.cpp
  src/terrain_store.cpp
  src/text.cpp
  src/transform_file.cpp
)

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

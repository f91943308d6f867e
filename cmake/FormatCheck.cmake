# Script for the format-check target: fails when a tracked C++ file differs from .clang-format's layout.
# Usage: cmake -DROOT=<source dir> -DCLANG_FORMAT=<path> -P FormatCheck.cmake
execute_process(COMMAND git ls-files -- "*.cpp" "*.h" WORKING_DIRECTORY "${ROOT}"
                OUTPUT_VARIABLE files RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "format-check: git ls-files failed in ${ROOT}")
endif()
string(REPLACE "\n" ";" files "${files}")
list(FILTER files EXCLUDE REGEX "^tests/core/layering_fixture/")
execute_process(COMMAND "${CLANG_FORMAT}" --dry-run --Werror ${files} WORKING_DIRECTORY "${ROOT}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "format-check: run clang-format -i on the files above")
endif()

# Script (cmake -P) that writes the source revision header: `git describe --always --dirty` of SOURCE_DIR, or
# "unknown" outside a git checkout. Rewritten only when the text changes, so a build without new commits
# recompiles nothing. Used where results must not be reused across code changes (tilam study's fingerprints).
execute_process(COMMAND git -C "${SOURCE_DIR}" describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE revision OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR revision STREQUAL "")
  set(revision "unknown")
endif()
set(text "#pragma once\n// Generated at build time by cmake/SourceRevision.cmake.\n#define TILAM_SOURCE_REVISION \"${revision}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()

# The one place where target defaults are applied.

# tilam_target_defaults(<target>): C++17, the project's warning set, warnings as errors when TILAM_WERROR,
# and source paths (assertion messages, __FILE__) relative to the source tree, so that no binary embeds the
# directory it was built in.
function(tilam_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${TILAM_WERROR}>:-Werror>
                                             -ffile-prefix-map=${PROJECT_SOURCE_DIR}/=)
  endif()
endfunction()

# tilam_library(<name> <folder-alias> SOURCES ...): a static library tilam_<name> with alias tilam::<name>,
# public headers under <folder>/include.
function(tilam_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(tilam_${name} STATIC ${ARG_SOURCES})
  add_library(tilam::${name} ALIAS tilam_${name})
  target_include_directories(tilam_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  set_target_properties(tilam_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  tilam_target_defaults(tilam_${name})
endfunction()

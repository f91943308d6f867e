# Fails when the link graph is not the architecture (docs/architecture.md §Link graph):
#   - each library and executable links exactly the TILAM layers it includes: a `#include "tilam/io/..."` in
#     its folders needs tilam::io among its direct links, and a direct link to tilam::io needs such an include;
#   - links point down the layers only (app -> widgets -> inspector, serial, emulate -> drivers, live, foxglove
#     -> io -> core);
#   - core, io, drivers, live, foxglove, emulate, capture and inspector (the inspector's model, widgets/model) link no Qt,
#     VTK, PCL or OpenCV; the `tilam` executable links no widgets, Qt (QtCore reaches it only through
#     tilam::serial), VTK or PCL; only tilam-bench-peers links PCL (tilam::pcl);
#   - only tilam::io links FreeType (the text of the study's heat maps, io/heatmap_image.h): one place draws text,
#     and what links io gets it privately.
# Usage: cmake -DROOT=<source dir> -DGRAPH=<link_graph.cmake> -P check_link_graph.cmake
# GRAPH sets TARGETS and, per target T, T_DIRS (folders relative to ROOT) and T_LINKS (its LINK_LIBRARIES);
# tests/core/CMakeLists.txt generates it from the real targets.
cmake_minimum_required(VERSION 3.22)
if(NOT DEFINED ROOT OR NOT DEFINED GRAPH)
  message(FATAL_ERROR "check_link_graph: pass -DROOT=<source dir> -DGRAPH=<link_graph.cmake>")
endif()
include("${GRAPH}")

set(layers core io drivers live foxglove serial emulate capture inspector widgets)
set(rank_core 0)
set(rank_io 1)
set(rank_drivers 2)
set(rank_live 2)  # drivers/live and drivers/foxglove: beside tilam::drivers, linking none of it
set(rank_foxglove 2)
set(rank_serial 3)  # drivers/serial: ports for the drivers (Qt5::SerialPort)
set(rank_emulate 3)  # drivers/emulate: emulated devices on pseudo-terminals, backed by the simulator
set(rank_capture 3)  # drivers/capture: stop-scan-go capture (the drivers and tilam::io's recorder)
set(rank_inspector 3)
set(rank_widgets 4)
set(rank_app 5)

# The layer of a target name: tilam_core / tilam::core -> core; executables -> app; anything else -> "".
function(layer_of name out)
  set(result "")
  foreach(l IN LISTS layers)
    if(name STREQUAL "tilam_${l}" OR name STREQUAL "tilam::${l}")
      set(result "${l}")
    endif()
  endforeach()
  if(name STREQUAL "tilam" OR name STREQUAL "tilam-inspector" OR name STREQUAL "tilam-bench-peers" OR
     name STREQUAL "tilam-robot")
    set(result app)
  endif()
  set(${out} "${result}" PARENT_SCOPE)
endfunction()

set(violations "")
foreach(target IN LISTS TARGETS)
  layer_of("${target}" own)
  # The TILAM layers its files include.
  set(included "")
  foreach(dir IN LISTS ${target}_DIRS)
    file(GLOB files LIST_DIRECTORIES false "${ROOT}/${dir}/*.h" "${ROOT}/${dir}/*.cpp")
    if(dir MATCHES "/include$")
      file(GLOB_RECURSE files LIST_DIRECTORIES false "${ROOT}/${dir}/*.h")
    endif()
    foreach(f IN LISTS files)
      file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"tilam/")
      foreach(line IN LISTS lines)
        if(line MATCHES "\"tilam/([a-z]+)/")
          set(l "${CMAKE_MATCH_1}")
          if(l IN_LIST layers AND NOT l STREQUAL own)
            list(APPEND included "${l}")
            file(RELATIVE_PATH rel "${ROOT}" "${f}")
            set(where_${l} "${rel}")
          endif()
        endif()
      endforeach()
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES included)

  # The TILAM layers and the outside libraries it links directly.
  set(linked "")
  foreach(lib IN LISTS ${target}_LINKS)
    layer_of("${lib}" l)
    if(l)
      list(APPEND linked "${l}")
      if(NOT rank_${l} LESS rank_${own})
        set(violations "${violations}\n  ${target} links ${lib}, which is not below it (${own})")
      endif()
    endif()
    if(own STREQUAL "core" OR own STREQUAL "io" OR own STREQUAL "drivers" OR own STREQUAL "live" OR
       own STREQUAL "foxglove" OR own STREQUAL "emulate" OR own STREQUAL "capture" OR
       own STREQUAL "inspector"
       OR target STREQUAL "tilam")
      if(lib MATCHES "^(Qt5::|VTK::|tilam::pcl$|pcl_|vtk|opencv_)")
        set(violations "${violations}\n  ${target} links ${lib}: ${own} must start and run without Qt, VTK, PCL or OpenCV")
      endif()
    endif()
    if(lib MATCHES "^Freetype::" AND NOT own STREQUAL "io")
      set(violations "${violations}\n  ${target} links ${lib}: only tilam::io may (io/heatmap_image.h draws the text)")
    endif()
    if(lib STREQUAL "tilam::pcl" AND NOT target STREQUAL "tilam-bench-peers")
      set(violations "${violations}\n  ${target} links tilam::pcl: only tilam-bench-peers and the oracle tests may")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES linked)

  foreach(l IN LISTS included)
    if(NOT l IN_LIST linked)
      set(violations "${violations}\n  ${target} includes tilam/${l}/ (${where_${l}}) but does not link tilam::${l}")
    endif()
  endforeach()
  foreach(l IN LISTS linked)
    if(NOT l IN_LIST included)
      set(violations "${violations}\n  ${target} links tilam::${l} but no file of it includes a tilam/${l}/ header")
    endif()
  endforeach()
endforeach()

if(violations)
  message(FATAL_ERROR "link graph violations:${violations}")
endif()
list(LENGTH TARGETS n)
message(STATUS "link graph: ok (${n} targets)")

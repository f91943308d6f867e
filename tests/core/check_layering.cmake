# Fails when a layer includes headers it must not see (docs/architecture.md §Layers: app -> widgets -> drivers -> io -> core).
#   core/                 : no Qt, VTK or PCL anywhere
#   io/                   : no Qt, VTK, PCL or OpenCV anywhere (its few libraries are liblzf, libpng, libtiff)
#   drivers/ headers      : no Qt Widgets, VTK or PCL in public headers
#   widgets/model/        : no Qt, VTK or PCL anywhere (tilam::inspector, the inspector's model)
# Usage: cmake -DROOT=<source dir> -P check_layering.cmake
if(NOT DEFINED ROOT)
  message(FATAL_ERROR "check_layering: pass -DROOT=<source dir>")
endif()

set(violations "")
function(check_files glob_dir pattern label)
  file(GLOB_RECURSE files LIST_DIRECTORIES false "${ROOT}/${glob_dir}/*.h" "${ROOT}/${glob_dir}/*.hpp"
       "${ROOT}/${glob_dir}/*.cpp")
  foreach(f IN LISTS files)
    file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
    foreach(line IN LISTS lines)
      if(line MATCHES "${pattern}")
        file(RELATIVE_PATH rel "${ROOT}" "${f}")
        set(violations "${violations}\n  ${rel}: ${line}  (${label})")
      endif()
    endforeach()
  endforeach()
  set(violations "${violations}" PARENT_SCOPE)
endfunction()

set(qt_vtk_pcl "#[ \t]*include[ \t]*[<\"](Q[A-Za-z]|qt|vtk|pcl/)")
set(widgets_vtk_pcl "#[ \t]*include[ \t]*[<\"](QtWidgets|QWidget|QMainWindow|QApplication|vtk|pcl/|QVTK)")
check_files(core "${qt_vtk_pcl}" "core must not include Qt, VTK or PCL")
set(qt_vtk_pcl_cv "#[ \t]*include[ \t]*[<\"](Q[A-Za-z]|qt|vtk|pcl/|opencv)")
check_files(io "${qt_vtk_pcl_cv}" "io must not include Qt, VTK, PCL or OpenCV")
check_files(drivers/include "${widgets_vtk_pcl}" "drivers public headers must not include widgets, VTK or PCL")
check_files(widgets/model "${qt_vtk_pcl}" "widgets/model must not include Qt, VTK or PCL")

if(violations)
  message(FATAL_ERROR "layering violations:${violations}")
endif()
message(STATUS "layering: ok")

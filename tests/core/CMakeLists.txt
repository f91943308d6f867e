tilam_add_test(core_tests
  SOURCES format_test.cpp rotation_test.cpp scan_test.cpp point_cloud_test.cpp session_test.cpp trajectory_test.cpp
          terrain_profile_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(ground_tests
  SOURCES ground_filter_test.cpp ground_map_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(localization_tests
  SOURCES ekf_test.cpp evaluation_test.cpp initial_search_test.cpp smoother_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(registration_tests
  SOURCES registration_kdtree_test.cpp registration_voxel_test.cpp registration_local_geometry_test.cpp
          registration_icp_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(terrain_tests
  SOURCES terrain_model_test.cpp
  LIBS tilam::core
  LABELS core)

# The architecture check: core/ must not include Qt, VTK or PCL (docs/architecture.md §Layers).
add_test(NAME Layering.CoreIncludesNoQtVtkPcl
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.CoreIncludesNoQtVtkPcl PROPERTIES LABELS core)

# ... and the check can fail: on a fixture tree whose core/ includes <QString> it must report an error.
add_test(NAME Layering.CheckRejectsQtInCore
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering_fixture
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.CheckRejectsQtInCore PROPERTIES
  PASS_REGULAR_EXPRESSION "core/src/bad.cpp: #include <QString>" LABELS core)
# ... and on the same tree whose inspector model (widgets/model) includes VTK.
add_test(NAME Layering.CheckRejectsVtkInInspectorModel
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering_fixture
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.CheckRejectsVtkInInspectorModel PROPERTIES
  PASS_REGULAR_EXPRESSION "widgets/model/src/bad_vtk.cpp: #include <vtkActor.h>" LABELS core)

# The link graph is the architecture: every target links exactly the layers it includes, downwards only, and
# the command line links no Qt, VTK, PCL or OpenCV. The graph is generated from the real targets.
set(graph_targets tilam_core tilam_io tilam_drivers tilam_live tilam_foxglove tilam_inspector tilam_widgets tilam
                  tilam-inspector tilam-bench-peers tilam-robot)
set(graph "set(TARGETS ${graph_targets})\n")
foreach(t IN LISTS graph_targets)
  get_target_property(dir ${t} SOURCE_DIR)
  get_target_property(sources ${t} SOURCES)
  set(dirs "")
  foreach(src IN LISTS sources)
    get_filename_component(d "${dir}/${src}" DIRECTORY)
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${d}")
    list(APPEND dirs "${rel}")
  endforeach()
  if(IS_DIRECTORY "${dir}/include")
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${dir}/include")
    list(APPEND dirs "${rel}")
  endif()
  list(REMOVE_DUPLICATES dirs)
  string(APPEND graph "set(${t}_DIRS ${dirs})\nset(${t}_LINKS \"$<TARGET_PROPERTY:${t},LINK_LIBRARIES>\")\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/link_graph.cmake CONTENT "${graph}")
add_test(NAME Layering.LinkGraphIsTheArchitecture
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DGRAPH=${CMAKE_CURRENT_BINARY_DIR}/link_graph.cmake
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_link_graph.cmake)
set_tests_properties(Layering.LinkGraphIsTheArchitecture PROPERTIES LABELS core)

# ... and the check fails on wrong graphs: a link nothing includes, an include without its link, PCL in tilam.
set(fixture ${CMAKE_CURRENT_SOURCE_DIR}/link_graph_fixture)
foreach(case_and_message
    "unused_link|tilam_drivers links tilam::io but no file of it includes a tilam/io/ header"
    "missing_link|tilam includes tilam/io/ \\(app/cli/main.cpp\\) but does not link tilam::io"
    "pcl_in_tilam|tilam links tilam::pcl: only tilam-bench-peers"
    "qt_in_inspector|tilam_inspector links Qt5::Widgets: inspector must start and run without Qt"
    "freetype_in_drivers|tilam_drivers links Freetype::Freetype: only tilam::io may")
  string(REPLACE "|" ";" parts "${case_and_message}")
  list(GET parts 0 case)
  list(GET parts 1 expected)
  add_test(NAME Layering.LinkGraphCheckRejects_${case}
    COMMAND ${CMAKE_COMMAND} -DROOT=${fixture} -DGRAPH=${fixture}/${case}.cmake
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_link_graph.cmake)
  set_tests_properties(Layering.LinkGraphCheckRejects_${case} PROPERTIES PASS_REGULAR_EXPRESSION "${expected}"
                                                                       LABELS core)
endforeach()

# The shipped executables: tilam loads no PCL, VTK, Qt GUI or OpenCV (its start-up cost; QtCore and QtSerialPort
# only, for the serial ports of its device commands), and no shipped binary embeds the source directory. The same
# check must reject tilam-bench-peers, which loads PCL and VTK.
add_test(NAME Layering.TilamLoadsNoPclVtkQtOpenCv
  COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:tilam> -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DALLOW_QT_CORE=ON
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_binary.cmake)
add_test(NAME Layering.TilamRobotLoadsNoPclVtkQtOpenCv
  COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:tilam-robot> -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DALLOW_QT_CORE=ON
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_binary.cmake)
set_tests_properties(Layering.TilamRobotLoadsNoPclVtkQtOpenCv PROPERTIES LABELS core)
add_test(NAME Layering.BinaryCheckRejectsPclInBenchPeers
  COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:tilam-bench-peers> -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_binary.cmake)
set_tests_properties(Layering.BinaryCheckRejectsPclInBenchPeers PROPERTIES
  PASS_REGULAR_EXPRESSION "loads [0-9]+ PCL/VTK/Qt/OpenCV libraries, e.g. libpcl" LABELS core)
add_test(NAME Layering.tilam-inspectorEmbedsNoSourcePath
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY=$<TARGET_FILE:tilam-inspector> -DALLOW_LIBS=ON
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_binary.cmake)
set_tests_properties(Layering.TilamLoadsNoPclVtkQtOpenCv Layering.tilam-inspectorEmbedsNoSourcePath
                     PROPERTIES LABELS core)

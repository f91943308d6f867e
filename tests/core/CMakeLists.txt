tilam_add_test(core_tests
  SOURCES format_test.cpp rotation_test.cpp scan_test.cpp point_cloud_test.cpp session_test.cpp trajectory_test.cpp
          terrain_profile_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(ground_tests
  SOURCES ground_filter_test.cpp
  LIBS tilam::core
  LABELS core)

tilam_add_test(localization_tests
  SOURCES ekf_test.cpp evaluation_test.cpp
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

# The architecture check: core/ must not include Qt, VTK or PCL (DESIGN.md §2).
add_test(NAME Layering.CoreIncludesNoQtVtkPcl
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.CoreIncludesNoQtVtkPcl PROPERTIES LABELS core)

# ... and the check can fail: on a fixture tree whose core/ includes <QString> it must report an error.
add_test(NAME Layering.CheckRejectsQtInCore
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering_fixture
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(Layering.CheckRejectsQtInCore PROPERTIES
  PASS_REGULAR_EXPRESSION "core/src/bad.cpp: #include <QString>" LABELS core)

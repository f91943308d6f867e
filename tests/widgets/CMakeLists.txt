add_subdirectory(model)

# Rendering tests: they need an X display (packaging/test.sh runs CTest under xvfb-run).
tilam_add_test(widgets_tests
  SOURCES scene_view_test.cpp golden_views_test.cpp main_window_test.cpp live_window_test.cpp task_runner_test.cpp widgets_test_env.cpp model/model_test_env.cpp golden_image.cpp golden_image_test.cpp profile_chart_test.cpp
  LIBS tilam::inspector tilam::widgets tilam::live tilam::io tilam::drivers Qt5::Test VTK::GUISupportQt
  LABELS widgets)
# Golden images are read from (and, with TILAM_UPDATE_GOLDENS=1, written to) the source tree: golden/README.md.
target_compile_definitions(widgets_tests PRIVATE TILAM_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
# The live-mode tests run the real robot daemon.
target_compile_definitions(widgets_tests PRIVATE TILAM_ROBOT_EXE="$<TARGET_FILE:tilam-robot>")
add_dependencies(widgets_tests tilam-robot)

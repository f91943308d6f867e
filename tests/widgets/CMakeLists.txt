# Rendering tests: they need an X display (packaging/test.sh runs CTest under xvfb-run).
tilam_add_test(widgets_tests
  SOURCES cloud_view_test.cpp
  LIBS tilam::widgets Qt5::Test
  LABELS widgets)

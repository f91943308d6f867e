# The inspector model (tilam::inspector) without a display: scenes, the merge session, the export jobs, the live
# robot's stream.
tilam_add_test(inspector_model_tests
  SOURCES inspector_model_test.cpp live_model_test.cpp point_octree_test.cpp scenes_test.cpp model_test_env.cpp
  LIBS tilam::inspector tilam::io tilam::drivers tilam::foxglove
  LABELS widgets)

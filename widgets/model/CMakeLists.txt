# tilam::inspector -- what the inspector holds and decides (document, runs, views as scenes, colours, the merge
# session, the export jobs, the live robot's decoded stream), without Qt or VTK: tilam::widgets draws it, tests
# check it without a display.
tilam_library(inspector SOURCES
  include/tilam/inspector/cloud_colors.h
  include/tilam/inspector/document.h
  include/tilam/inspector/inspector_model.h
  include/tilam/inspector/live_model.h
  include/tilam/inspector/point_octree.h
  include/tilam/inspector/scene.h
  include/tilam/inspector/scenes.h
  src/cloud_colors.cpp
  src/document.cpp
  src/inspector_model.cpp
  src/live_model.cpp
  src/point_octree.cpp
  src/scene.cpp
  src/scene_parts.cpp
  src/scene_parts.h
  src/scenes.cpp
)
target_link_libraries(tilam_inspector PUBLIC tilam::core PRIVATE tilam::io tilam::foxglove)

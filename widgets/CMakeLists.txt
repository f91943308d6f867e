# tilam::widgets -- Qt5 Widgets + VTK views. The only library besides app/ that sees Qt Widgets or VTK. Its
# public headers show Qt Widgets and core types only: VTK (behind SceneView's pimpl), Qt Charts and io are
# private.

set(CMAKE_AUTOMOC ON)
tilam_library(widgets SOURCES
  include/tilam/widgets/cloud_colors.h
  include/tilam/widgets/document.h
  include/tilam/widgets/main_window.h
  include/tilam/widgets/parameters_panel.h
  include/tilam/widgets/profile_chart.h
  include/tilam/widgets/scene.h
  include/tilam/widgets/scene_view.h
  include/tilam/widgets/scenes.h
  include/tilam/widgets/task_runner.h
  src/cloud_colors.cpp
  src/document.cpp
  src/main_window.cpp
  src/parameters_panel.cpp
  src/profile_chart.cpp
  src/scene.cpp
  src/scene_view.cpp
  src/scenes.cpp
  src/task_runner.cpp
)
target_link_libraries(tilam_widgets
  PUBLIC tilam::core Qt5::Widgets
  PRIVATE tilam::io Qt5::Charts ${TILAM_VTK_MODULES})
vtk_module_autoinit(TARGETS tilam_widgets MODULES ${TILAM_VTK_MODULES})

# tilam::widgets -- Qt5 Widgets + VTK views. The only library besides app/ that sees Qt Widgets or VTK.
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel FiltersCore GUISupportQt InteractionStyle IOImage RenderingCore RenderingOpenGL2
  RenderingFreeType RenderingAnnotation)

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
  PUBLIC tilam::drivers Qt5::Widgets Qt5::Charts ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS tilam_widgets MODULES ${VTK_LIBRARIES})

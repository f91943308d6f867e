# tilam::widgets -- Qt5 Widgets + VTK views. The only library besides app/ that sees Qt Widgets or VTK.
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel GUISupportQt InteractionStyle IOImage RenderingCore RenderingOpenGL2
  RenderingFreeType RenderingAnnotation)

set(CMAKE_AUTOMOC ON)
tilam_library(widgets SOURCES
  include/tilam/widgets/cloud_view.h
  include/tilam/widgets/main_window.h
  src/cloud_view.cpp
  src/main_window.cpp
)
target_link_libraries(tilam_widgets
  PUBLIC tilam::drivers Qt5::Widgets ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS tilam_widgets MODULES ${VTK_LIBRARIES})

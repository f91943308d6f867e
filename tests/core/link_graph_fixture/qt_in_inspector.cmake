# The inspector's model links Qt Widgets.
set(TARGETS tilam_inspector)
set(tilam_inspector_DIRS widgets/model/src)
set(tilam_inspector_LINKS tilam::core Qt5::Widgets)

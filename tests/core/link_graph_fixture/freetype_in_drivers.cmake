# drivers links FreeType, which only io may (the heat maps' text).
set(TARGETS tilam_drivers)
set(tilam_drivers_DIRS drivers/src)
set(tilam_drivers_LINKS tilam::core Freetype::Freetype)

# drivers links io, which none of its files includes.
set(TARGETS tilam_drivers)
set(tilam_drivers_DIRS drivers/src)
set(tilam_drivers_LINKS tilam::core tilam::io)

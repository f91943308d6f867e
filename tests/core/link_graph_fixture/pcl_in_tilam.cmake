# tilam links PCL.
set(TARGETS tilam)
set(tilam_DIRS app/cli)
set(tilam_LINKS tilam::core tilam::io tilam::pcl)

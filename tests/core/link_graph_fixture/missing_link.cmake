# tilam includes io but links only core (it gets io's symbols some other way, which the graph must not hide).
set(TARGETS tilam)
set(tilam_DIRS app/cli)
set(tilam_LINKS tilam::core)

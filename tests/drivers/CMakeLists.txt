tilam_add_test(drivers_tests
  SOURCES
    sim_laser_test.cpp
    sim_robot_test.cpp
    sim_simulator_test.cpp
    sim_world_test.cpp
  LIBS tilam::drivers TBB::tbb
  LABELS drivers)

# tilam::drivers -- device protocols, transports and the simulator backend (drivers/sim).
tilam_library(drivers SOURCES
  src/sim/world.cpp
  src/sim/simulator.cpp
)
target_link_libraries(tilam_drivers PUBLIC tilam::io PRIVATE TBB::tbb)

# tilam::drivers -- device protocols (pure: bytes in, typed messages out, and commands to bytes; src/lms200,
# src/nav440, src/arcos, src/dynamixel), the device drivers over a ByteLink (link.h; src/lms200/scanner.cpp), and
# the simulator backend (src/sim). Beside it: serial (ports through Qt5::SerialPort), emulate (emulated
# devices on pseudo-terminals) and capture (stop-scan-go capture into a session).
tilam_library(drivers SOURCES
  src/arcos/packet.cpp
  src/arcos/robot.cpp
  src/dynamixel/protocol.cpp
  src/link.cpp
  src/dynamixel/turntable.cpp
  src/lms200/scanner.cpp
  src/lms200/telegram.cpp
  src/nav440/imu.cpp
  src/nav440/packet.cpp
  src/sim/laser.cpp
  src/sim/path.cpp
  src/sim/replay.cpp
  src/sim/robot_on_terrain.cpp
  src/sim/simulator.cpp
  src/sim/wheel_slip.cpp
  src/sim/world.cpp
  src/sim/world_generator.cpp
)
target_link_libraries(tilam_drivers PUBLIC tilam::core PRIVATE TBB::tbb)

add_subdirectory(foxglove)
add_subdirectory(live)
add_subdirectory(serial)
add_subdirectory(emulate)
add_subdirectory(capture)

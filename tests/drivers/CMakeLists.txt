tilam_add_test(drivers_tests
  SOURCES
    arcos_packet_test.cpp
    dynamixel_protocol_test.cpp
    lms200_telegram_test.cpp
    nav440_packet_test.cpp
    sim_laser_test.cpp
    sim_robot_test.cpp
    sim_simulator_test.cpp
    sim_wheel_slip_test.cpp
    sim_world_test.cpp
  LIBS tilam::drivers TBB::tbb
  LABELS drivers)

# The device drivers through real serial ports (tilam::serial) on emulated devices' pseudo-terminals
# (tilam::emulate): baud switches, faults, vanished ports.
tilam_add_test(device_tests
  SOURCES
    arcos_emulated_test.cpp
    lms200_emulated_test.cpp
    nav440_emulated_test.cpp
    turntable_emulated_test.cpp
  LIBS tilam::serial tilam::emulate tilam::drivers
  LABELS drivers)

# Stop-scan-go capture on a whole emulated robot (four pseudo-terminals), against the emulated world.
tilam_add_test(capture_tests
  SOURCES capture_emulated_test.cpp
  LIBS tilam::capture tilam::emulate tilam::serial tilam::io tilam::drivers nlohmann_json::nlohmann_json
  LABELS drivers)

# Ground separation (core) on simulated scans with the ray caster's true labels.
tilam_add_test(ground_sim_tests
  SOURCES ground_filter_sim_test.cpp ground_map_sim_test.cpp
  LIBS tilam::drivers
  LABELS drivers)

# The TILAM pipeline and its baselines on simulated sessions (ground truth as the oracle).
tilam_add_test(pipeline_sim_tests
  SOURCES pipeline_sim_test.cpp pipeline_online_test.cpp initial_search_sim_test.cpp
  LIBS tilam::drivers
  LABELS drivers)

# The interactive ICP merge engine (core) on a simulated session, against its ground truth.
tilam_add_test(map_builder_sim_tests
  SOURCES map_builder_sim_test.cpp
  LIBS tilam::drivers
  LABELS drivers)

# The terrain-inclination models (core) on simulated scans, against the simulator's contact model.
tilam_add_test(terrain_sim_tests
  SOURCES terrain_sim_test.cpp
  LIBS tilam::drivers
  LABELS drivers)

# Accuracy regression with sensor noise: every method on the full-resolution paper scenario, seeds 1-5, each
# mean marker error under a bound from a recorded measurement. Its own executable, so CTest runs it beside
# the other suites.
tilam_add_test(pipeline_noise_tests
  SOURCES pipeline_noise_test.cpp
  LIBS tilam::drivers
  LABELS drivers)

# results_store.h (io) on simulated runs: what tilam process writes reads back as the run.
tilam_add_test(results_store_sim_tests
  SOURCES results_store_sim_test.cpp
  LIBS tilam::drivers tilam::io
  LABELS drivers)

# The protocol and device tests again under AddressSanitizer and UndefinedBehaviorSanitizer: the code that takes
# bytes from outside -- the protocol layers, the host drivers, the serial ports, the emulated devices and the
# simulator behind them, and the capture (the sources of tilam::drivers, serial, emulate and capture) -- is
# compiled instrumented into this executable itself; tilam::core and tilam::io are linked as built (the fuzz
# targets run them under the sanitizers). CTest names its cases asan.<suite>.<case>.
set(asan_sources
  arcos_packet_test.cpp dynamixel_protocol_test.cpp lms200_telegram_test.cpp nav440_packet_test.cpp
  arcos_emulated_test.cpp lms200_emulated_test.cpp nav440_emulated_test.cpp turntable_emulated_test.cpp
  capture_emulated_test.cpp)
set(asan_includes "")
foreach(lib tilam_drivers tilam_serial tilam_emulate tilam_capture)
  get_target_property(dir ${lib} SOURCE_DIR)
  get_target_property(sources ${lib} SOURCES)
  foreach(s IN LISTS sources)
    if(NOT IS_ABSOLUTE "${s}")
      set(s "${dir}/${s}")
    endif()
    list(APPEND asan_sources "${s}")
  endforeach()
  list(APPEND asan_includes "${dir}/include")
endforeach()
add_executable(driver_asan_tests ${asan_sources})
tilam_target_defaults(driver_asan_tests)
target_include_directories(driver_asan_tests PRIVATE ${asan_includes})
set(asan_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined)
# GCC 12's -Wmaybe-uninitialized gives false positives on std::variant under the sanitizers' instrumentation.
# -g1: line tables, enough for the sanitizers' stack traces (file, line, function), at half the compile time of -g.
target_compile_options(driver_asan_tests PRIVATE -O1 -g1 -fno-omit-frame-pointer ${asan_flags} -D_GLIBCXX_ASSERTIONS
                                                 -Wno-maybe-uninitialized)
target_link_options(driver_asan_tests PRIVATE ${asan_flags})
target_include_directories(driver_asan_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
tilam_test_definitions(driver_asan_tests)
target_link_libraries(driver_asan_tests PRIVATE tilam::core tilam::io Qt5::SerialPort TBB::tbb Threads::Threads util
                                                nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
gtest_discover_tests(driver_asan_tests TEST_PREFIX "asan." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "drivers;asan" SKIP_REGULAR_EXPRESSION "${TILAM_GTEST_SKIPPED}"
                                ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")

# The terrain's observability of position (core) on simulated sessions: the node map against the true surface,
# report.json's section, the EKF's along-track consistency at the markers.
tilam_add_test(observability_sim_tests
  SOURCES observability_sim_test.cpp
  LIBS tilam::drivers tilam::io nlohmann_json::nlohmann_json
  LABELS drivers)

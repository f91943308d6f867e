# With the check of Foxglove's JSON Schema subset (foxglove_json_schema.h) and tilam-robot's own channels and
# services (tilam_robot_live) on a loopback server: every JSON schema it advertises is in the subset, every
# message kind fits its schema (robot_json_schema_test.cpp).
tilam_add_test(live_tests
  SOURCES base64_test.cpp endpoint_test.cpp foxglove_protocol_test.cpp live_server_test.cpp raw_websocket.cpp
          foxglove_json_schema.cpp foxglove_json_schema_test.cpp robot_json_schema_test.cpp
  LIBS tilam::live tilam_robot_live tilam::drivers nlohmann_json::nlohmann_json
  LABELS live)

# Our own client of a live robot (LiveClient + the foxglove decoders), run by robot_live_test.sh beside the npm one.
add_executable(live_probe live_probe.cpp)
tilam_target_defaults(live_probe)
target_link_libraries(live_probe PRIVATE tilam::live tilam::foxglove nlohmann_json::nlohmann_json)

# The npm conformance client (@foxglove/ws-protocol, locked in conformance/package-lock.json), installed into the
# build tree by a fixture test; its own unit tests of the value checks.
set(TILAM_NODE_DIR ${CMAKE_CURRENT_BINARY_DIR}/conformance-node)
add_test(NAME live.npm_client_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/conformance/install.sh ${TILAM_NODE_DIR})
set_tests_properties(live.npm_client_install PROPERTIES FIXTURES_SETUP live_npm LABELS live TIMEOUT 300)
add_test(NAME live.npm_value_checks COMMAND node --test ${TILAM_NODE_DIR}/check.test.mjs)
set_tests_properties(live.npm_value_checks PROPERTIES FIXTURES_REQUIRED live_npm LABELS live TIMEOUT 120)

# tilam-robot --sim end to end: the npm client and ours at the same time, the final state against the batch run
# on the recording, token refusals, clean SIGTERM (robot_live_test.sh); SIGKILL mid-run (robot_kill_test.sh).
add_test(NAME live.robot_streams_to_the_npm_client_and_ours
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_live_test.sh $<TARGET_FILE:tilam-robot> $<TARGET_FILE:tilam>
                 ${TILAM_NODE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/robot-live $<TARGET_FILE:live_probe>)
set_tests_properties(live.robot_streams_to_the_npm_client_and_ours PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS live TIMEOUT 900)
add_test(NAME live.robot_killed_mid_run_leaves_a_valid_session
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_kill_test.sh $<TARGET_FILE:tilam-robot> $<TARGET_FILE:tilam>
                 ${CMAKE_CURRENT_BINARY_DIR}/robot-kill)
set_tests_properties(live.robot_killed_mid_run_leaves_a_valid_session PROPERTIES LABELS live TIMEOUT 900)
add_test(NAME live.robot_under_load_keeps_healthy_clients_and_bounds_a_stalled_one
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_load_test.sh $<TARGET_FILE:tilam-robot> ${TILAM_NODE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/robot-load $<TARGET_FILE:live_probe>)
set_tests_properties(live.robot_under_load_keeps_healthy_clients_and_bounds_a_stalled_one PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS live TIMEOUT 900)
# The inspector and the npm client watching one run at the same time (robot_inspector_test.sh; needs X).
add_test(NAME live.robot_streams_to_the_inspector_and_the_npm_client_at_once
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_inspector_test.sh $<TARGET_FILE:tilam-robot>
                 $<TARGET_FILE:tilam-inspector> ${TILAM_NODE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/robot-inspector)
set_tests_properties(live.robot_streams_to_the_inspector_and_the_npm_client_at_once PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS "live;widgets" TIMEOUT 900)
# tilam-robot on the emulated devices (capture + pipeline + recording) streaming to the inspector.
add_test(NAME live.robot_on_emulated_devices_streams_to_the_inspector
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_devices_test.sh $<TARGET_FILE:tilam-robot>
                 $<TARGET_FILE:tilam-inspector> $<TARGET_FILE:tilam> ${TILAM_NODE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/robot-devices)
set_tests_properties(live.robot_on_emulated_devices_streams_to_the_inspector PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS "live;widgets;drivers" TIMEOUT 600)
# Clients connecting and leaving in a loop during a recorded run (robot_reconnect_test.sh).
add_test(NAME live.robot_serves_the_latched_state_to_every_reconnect_and_records_every_scan
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_reconnect_test.sh $<TARGET_FILE:tilam-robot>
                 $<TARGET_FILE:tilam> ${TILAM_NODE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/robot-reconnect)
set_tests_properties(live.robot_serves_the_latched_state_to_every_reconnect_and_records_every_scan PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS live TIMEOUT 900)

# The services /tilam/scan_now and /tilam/merge_now, called by the npm client and ours (robot_services_test.sh).
add_test(NAME live.robot_scan_now_and_merge_now_take_effect
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_services_test.sh $<TARGET_FILE:tilam-robot> ${TILAM_NODE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/robot-services $<TARGET_FILE:live_probe>)
set_tests_properties(live.robot_scan_now_and_merge_now_take_effect PROPERTIES
                     FIXTURES_REQUIRED live_npm LABELS live TIMEOUT 900)

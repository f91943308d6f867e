tilam_add_test(live_tests
  SOURCES base64_test.cpp foxglove_protocol_test.cpp live_server_test.cpp raw_websocket.cpp
  LIBS tilam::live nlohmann_json::nlohmann_json
  LABELS live)

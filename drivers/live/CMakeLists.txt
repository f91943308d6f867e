# tilam::live -- the Foxglove WebSocket protocol v1 (foxglove_protocol.h: pure encoders and decoders), a server
# (LiveServer) and a client (LiveClient) on websocketpp over standalone asio. websocketpp and asio are included
# by exactly one .cpp each (live_server.cpp, live_client.cpp): they compile slowly and never reach a header.
tilam_library(live SOURCES
  src/base64.cpp
  src/endpoint.cpp
  src/foxglove_protocol.cpp
  src/live_client.cpp
  src/live_server.cpp
)
target_link_libraries(tilam_live PUBLIC tilam::core PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(tilam_live PRIVATE ASIO_STANDALONE)

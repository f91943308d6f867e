# The foxglove.* payloads: round trips, the schemas against the official field lists, the PointCloud byte
# layout read back through protobuf's reflection (an independent decoder), and malformed input.
find_package(Protobuf REQUIRED)
tilam_add_test(foxglove_tests
  SOURCES messages_test.cpp schemas_test.cpp
  LIBS tilam::foxglove protobuf::libprotobuf
  LABELS live)

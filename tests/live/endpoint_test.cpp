#include <gtest/gtest.h>

#include "tilam/live/endpoint.h"

namespace tilam::live {
namespace {

TEST(Endpoint, ParsesHostsAddressesAndPorts) {
  for (const auto& [text, host, port] :
       {std::tuple{"127.0.0.1:8765", "127.0.0.1", 8765}, std::tuple{"robot.local:0", "robot.local", 0},
        std::tuple{"[::1]:65535", "::1", 65535}}) {
    Result<Endpoint> e = parseEndpoint(text);
    ASSERT_TRUE(e) << text << ": " << e.message();
    EXPECT_EQ(e->host, host);
    EXPECT_EQ(e->port, port);
  }
}

TEST(Endpoint, RefusesWhatIsNotHostColonPortAndQuotesIt) {
  for (const char* text : {"", "8765", ":8765", "robot:", "robot:http", "robot:65536", "robot:-1", "robot:87 65"}) {
    Result<Endpoint> e = parseEndpoint(text);
    ASSERT_FALSE(e) << text;
    EXPECT_EQ(e.message().rfind("'" + std::string(text) + "': ", 0), 0u) << e.message();
  }
}

}  // namespace
}  // namespace tilam::live

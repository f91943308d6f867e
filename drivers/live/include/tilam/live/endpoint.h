#pragma once
// "HOST:PORT" as the robot's --listen and the inspector's --connect take it.

#include <cstdint>
#include <string>
#include <string_view>

#include "tilam/core/result.h"

namespace tilam::live {

struct Endpoint {
  std::string host;  ///< a name or an address; an IPv6 address without its brackets
  std::uint16_t port = 0;
};

/// Parses "HOST:PORT" ("127.0.0.1:8765", "robot.local:0", "[::1]:8765"). The error quotes the text and says
/// what is wrong with it.
Result<Endpoint> parseEndpoint(std::string_view text);

}  // namespace tilam::live

#include "tilam/live/endpoint.h"

#include <charconv>

namespace tilam::live {

Result<Endpoint> parseEndpoint(std::string_view text) {
  const std::string quoted = "'" + std::string(text) + "'";
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == text.size())
    return Error(quoted + ": expected HOST:PORT, e.g. 127.0.0.1:8765");
  const std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size() || port > 65535)
    return Error(quoted + ": the port '" + std::string(port_text) + "' is not a number in 0..65535");
  std::string_view host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return Endpoint{std::string(host), static_cast<std::uint16_t>(port)};
}

}  // namespace tilam::live

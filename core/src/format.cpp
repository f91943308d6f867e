#include "tilam/core/format.h"

#include <cstdio>

namespace tilam {
namespace {

// printf into a string of the size printf asks for.
template <class... Args>
std::string printed(const char* format, Args... args) {
  char buffer[64];
  const int n = std::snprintf(buffer, sizeof(buffer), format, args...);
  if (n < 0) return std::string();
  const auto size = static_cast<std::size_t>(n);
  if (size < sizeof(buffer)) return std::string(buffer, size);
  std::string out(size, '\0');
  std::snprintf(out.data(), size + 1, format, args...);
  return out;
}

}  // namespace

std::string formatFixed(double value, int digits) { return printed("%.*f", digits, value); }

std::string formatCompact(double value) { return printed("%g", value); }

std::string formatZeroPadded(std::int64_t value, int width) {
  return printed("%0*lld", width, static_cast<long long>(value));
}

}  // namespace tilam

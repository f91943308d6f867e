#pragma once
// Numbers as text for reports, summaries and captions: the one formatter every layer uses, so that a value
// reads the same in report.md, on the console and in the inspector.

#include <cstdint>
#include <string>

namespace tilam {

/// `value` with `digits` digits after the decimal point, as printf's "%.*f" (rounded to nearest):
/// formatFixed(0.12345, 3) == "0.123", formatFixed(2.0, 1) == "2.0". Any magnitude fits (no truncation).
std::string formatFixed(double value, int digits);

/// `value` in printf's "%g" form (6 significant digits, no trailing zeros): "0.5", "2", "1e-07".
std::string formatCompact(double value);

/// `value` in decimal, zero-padded on the left to at least `width` digits, as "%0*lld": file names such as
/// formatZeroPadded(7, 3) + ".json" == "007.json". Wider values are written whole (formatZeroPadded(1234, 3)).
std::string formatZeroPadded(std::int64_t value, int width);

}  // namespace tilam

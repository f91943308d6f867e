#pragma once
// Per-point colours of a cloud for a colour mode (pure: no VTK, no Qt).

#include <optional>
#include <string>
#include <vector>

#include "tilam/inspector/scene.h"

namespace tilam::inspector {

/// The value range a ramp spans, for the colour bar.
struct ColorRamp {
  double lo = 0.0, hi = 1.0;
  bool grey = false;  ///< the intensity ramp; otherwise viridis
  std::string title;  ///< with unit: "height (m)"
};

struct CloudColors {
  std::vector<Rgb> rgb;                    ///< one per point
  std::optional<ColorRamp> ramp;           ///< set for Height and Intensity
  ColorMode mode_used = ColorMode::Class;  ///< after fallbacks (no labels -> Height, no intensity -> Height, ...)
};

/// Colours `cloud` by `mode` (see ColorMode for the rules and fallbacks); `fixed` for ColorMode::Fixed.
CloudColors colorCloud(const PointCloud& cloud, ColorMode mode, const Rgb& fixed);

}  // namespace tilam::inspector

#include "tilam/inspector/scene.h"

#include <algorithm>
#include <array>

namespace tilam::inspector {

const char* toString(ColorMode mode) {
  switch (mode) {
    case ColorMode::Class:
      return "class";
    case ColorMode::Height:
      return "height";
    case ColorMode::Intensity:
      return "intensity";
    case ColorMode::ScanIndex:
      return "scan";
    case ColorMode::Fixed:
      return "fixed";
  }
  return "?";
}

std::optional<ColorMode> colorModeFromString(const std::string& name) {
  for (ColorMode m :
       {ColorMode::Class, ColorMode::Height, ColorMode::Intensity, ColorMode::ScanIndex, ColorMode::Fixed})
    if (name == toString(m)) return m;
  return std::nullopt;
}

const char* toString(CameraPreset preset) {
  switch (preset) {
    case CameraPreset::ThreeQuarter:
      return "3/4";
    case CameraPreset::Top:
      return "top";
    case CameraPreset::Side:
      return "side";
    case CameraPreset::FollowPath:
      return "follow";
  }
  return "?";
}

std::optional<CameraPreset> cameraPresetFromString(const std::string& name) {
  for (CameraPreset p : {CameraPreset::ThreeQuarter, CameraPreset::Top, CameraPreset::Side, CameraPreset::FollowPath})
    if (name == toString(p)) return p;
  return std::nullopt;
}

std::size_t Scene::numPoints() const {
  std::size_t n = 0;
  for (const CloudLayer& l : clouds) n += l.cloud.size();
  return n;
}

namespace palette {

Rgb ramp(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const Rgb lo{68, 1, 84}, mid{33, 145, 140}, hi{253, 231, 37};
  const auto mix = [](const Rgb& a, const Rgb& b, double s) {
    const auto channel = [s](std::uint8_t x, std::uint8_t y) {
      return static_cast<std::uint8_t>(x + s * (static_cast<double>(y) - x) + 0.5);
    };
    return Rgb{channel(a.r, b.r), channel(a.g, b.g), channel(a.b, b.b)};
  };
  return t < 0.5 ? mix(lo, mid, 2.0 * t) : mix(mid, hi, 2.0 * t - 1.0);
}

Rgb grey(double t) {
  const auto v = static_cast<std::uint8_t>(40.0 + 215.0 * std::clamp(t, 0.0, 1.0) + 0.5);
  return Rgb{v, v, v};
}

Rgb category(int index) {
  static constexpr std::array<Rgb, 10> kTableau{{{31, 119, 180},
                                                 {255, 127, 14},
                                                 {44, 160, 44},
                                                 {214, 39, 40},
                                                 {148, 103, 189},
                                                 {140, 86, 75},
                                                 {227, 119, 194},
                                                 {127, 127, 127},
                                                 {188, 189, 34},
                                                 {23, 190, 207}}};
  return kTableau[static_cast<std::size_t>(std::abs(index)) % kTableau.size()];
}

Rgb forLabel(PointLabel label) {
  switch (label) {
    case PointLabel::Ground:
      return kGround;
    case PointLabel::NonGround:
      return kNonGround;
    case PointLabel::Unknown:
      break;
  }
  return kUnknown;
}

}  // namespace palette
}  // namespace tilam::inspector

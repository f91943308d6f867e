#include "tilam/inspector/cloud_colors.h"

#include <algorithm>
#include <cmath>

namespace tilam::inspector {
namespace {

// The q-quantile of `values` (copy; nth_element).
double quantile(std::vector<float> values, double q) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

CloudColors colorCloud(const PointCloud& cloud, ColorMode mode, const Rgb& fixed) {
  CloudColors out;
  if (mode == ColorMode::Class && !cloud.hasLabel()) mode = ColorMode::Height;
  if (mode == ColorMode::Intensity && !cloud.hasIntensity()) mode = ColorMode::Height;
  if (mode == ColorMode::ScanIndex && !cloud.hasLine()) mode = ColorMode::Height;
  out.mode_used = mode;
  out.rgb.resize(cloud.size());
  switch (mode) {
    case ColorMode::Class:
      for (std::size_t i = 0; i < cloud.size(); ++i) out.rgb[i] = palette::forLabel(cloud.label[i]);
      break;
    case ColorMode::Fixed:
      std::fill(out.rgb.begin(), out.rgb.end(), fixed);
      break;
    case ColorMode::ScanIndex:
      for (std::size_t i = 0; i < cloud.size(); ++i) out.rgb[i] = palette::category(std::max(cloud.line[i], 0));
      break;
    case ColorMode::Height: {
      double lo = 0.0, hi = 1.0;
      if (!cloud.empty()) {
        const auto [a, b] = std::minmax_element(cloud.points.begin(), cloud.points.end(),
                                                [](const auto& p, const auto& q) { return p.z() < q.z(); });
        lo = a->z();
        hi = std::max(b->z(), lo + 1e-6);
      }
      for (std::size_t i = 0; i < cloud.size(); ++i) out.rgb[i] = palette::ramp((cloud.points[i].z() - lo) / (hi - lo));
      out.ramp = ColorRamp{lo, hi, false, "height (m)"};
      break;
    }
    case ColorMode::Intensity: {
      // Percentiles, not extremes: one specular return would otherwise grey out the whole cloud.
      const double lo = quantile(cloud.intensity, 0.01);
      const double hi = std::max(quantile(cloud.intensity, 0.99), lo + 1e-6);
      for (std::size_t i = 0; i < cloud.size(); ++i) out.rgb[i] = palette::grey((cloud.intensity[i] - lo) / (hi - lo));
      out.ramp = ColorRamp{lo, hi, true, "intensity"};
      break;
    }
  }
  return out;
}

}  // namespace tilam::inspector

#include "tilam/drivers/sim/laser.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "noise.h"
#include "tilam/core/rotation.h"

namespace tilam::sim {
namespace {

int stepCount(double lo, double hi, double step) { return static_cast<int>(std::floor((hi - lo) / step + 1e-9)) + 1; }

struct LineResult {
  std::vector<RawMeasurement> measurements;
  std::vector<PointLabel> labels;
};

}  // namespace

int turntableLineCount(const LaserSensor& laser) {
  return stepCount(laser.turntable_min_deg, laser.turntable_max_deg, laser.turntable_step_deg);
}

int beamCount(const LaserSensor& laser) {
  return stepCount(laser.beam_min_deg, laser.beam_max_deg, laser.beam_step_deg);
}

double scanDuration(const LaserSensor& laser) { return turntableLineCount(laser) / laser.line_rate_hz; }

float nominalIntensity(SurfaceClass surface) {
  switch (surface) {
    case SurfaceClass::Ground:
      return 45.0f;
    case SurfaceClass::Trunk:
      return 110.0f;
    case SurfaceClass::Crown:
      return 70.0f;
    case SurfaceClass::Wall:
      return 160.0f;
  }
  throw std::invalid_argument("nominalIntensity: unknown SurfaceClass");
}

Scan simulateScan(const World& world, const LaserSensor& laser, const LaserReturnModel& model,
                  const Eigen::Isometry3d& T_W_L, std::uint64_t seed, int scan_index) {
  if (const Status status = laser.validate(); !status) throw std::invalid_argument("simulateScan: " + status.message());
  if (!(model.dropout_probability >= 0.0 && model.dropout_probability <= 1.0) ||
      !(model.intensity_noise >= 0.0 && std::isfinite(model.intensity_noise)))
    throw std::invalid_argument("simulateScan: dropout_probability must be in [0, 1], intensity_noise >= 0");

  const int lines = turntableLineCount(laser);
  const int beams = beamCount(laser);
  const Eigen::Vector3d origin_W = T_W_L.translation();
  const Eigen::Matrix3d R_W_L = T_W_L.linear();
  // Cast a little beyond the maximum so that noise can bring a far return back inside.
  const double cast_range = laser.range_max_m + 6.0 * laser.range_noise_m;
  const auto scan_key = static_cast<std::uint64_t>(static_cast<std::uint32_t>(scan_index));
  const detail::CounterNoise range_noise(seed, detail::Stream::LaserRange);
  const detail::CounterNoise dropout(seed, detail::Stream::LaserDropout);
  const detail::CounterNoise intensity_noise(seed, detail::Stream::LaserIntensity);

  std::vector<LineResult> results(static_cast<std::size_t>(lines));
  tbb::parallel_for(tbb::blocked_range<int>(0, lines), [&](const tbb::blocked_range<int>& range) {
    for (int i = range.begin(); i != range.end(); ++i) {
      LineResult& out = results[static_cast<std::size_t>(i)];
      out.measurements.reserve(static_cast<std::size_t>(beams));
      out.labels.reserve(static_cast<std::size_t>(beams));
      const double phi = (laser.turntable_min_deg + i * laser.turntable_step_deg) * kDegToRad;
      for (int j = 0; j < beams; ++j) {
        const double gamma = (laser.beam_min_deg + j * laser.beam_step_deg) * kDegToRad;
        const Eigen::Vector3d direction_W = (R_W_L * laserPointFromRaw(1.0, gamma, phi, laser.convention)).normalized();
        const std::optional<Hit> hit = world.castRay(origin_W, direction_W, cast_range);
        if (!hit) continue;
        const auto ray =
            static_cast<std::uint64_t>(i) * static_cast<std::uint64_t>(beams) + static_cast<std::uint64_t>(j);
        double range = hit->range_m + laser.range_noise_m * range_noise.gaussian(scan_key, ray);
        if (laser.range_resolution_m > 0.0)
          range = std::round(range / laser.range_resolution_m) * laser.range_resolution_m;
        if (range < laser.range_min_m || range > laser.range_max_m) continue;
        if (model.dropout_probability > 0.0 && dropout.uniform(scan_key, ray) < model.dropout_probability) continue;
        const double cos_incidence = std::abs(hit->normal_W.dot(direction_W));
        const double intensity = nominalIntensity(hit->surface) * (0.4 + 0.6 * cos_incidence) +
                                 model.intensity_noise * intensity_noise.gaussian(scan_key, ray);
        RawMeasurement m;
        m.range_m = range;
        m.beam_rad = gamma;
        m.turntable_rad = phi;
        m.intensity = static_cast<float>(std::clamp(std::round(intensity), 0.0, 255.0));
        m.line = i;
        out.measurements.push_back(m);
        out.labels.push_back(hit->surface == SurfaceClass::Ground ? PointLabel::Ground : PointLabel::NonGround);
      }
    }
  });

  Scan scan;
  scan.raw.convention = laser.convention;
  std::vector<PointLabel> labels;
  std::size_t total = 0;
  for (const LineResult& r : results) total += r.measurements.size();
  scan.raw.measurements.reserve(total);
  labels.reserve(total);
  for (LineResult& r : results) {
    scan.raw.measurements.insert(scan.raw.measurements.end(), r.measurements.begin(), r.measurements.end());
    labels.insert(labels.end(), r.labels.begin(), r.labels.end());
  }
  scan.cloud_L = laserPointsFromRaw(scan.raw);
  scan.cloud_L.label = std::move(labels);
  return scan;
}

}  // namespace tilam::sim

#pragma once
// Internal per-format readers and writers behind cloud_readers.h, and the non-finite point policy they
// share. Not installed; not part of the public API.

#include <cmath>
#include <string>
#include <string_view>

#include "tilam/core/result.h"
#include "tilam/io/cloud_readers.h"

namespace tilam::io_detail {

/// keepFinite for a point that is not finite.
Result<bool> keepNonFinite(const Eigen::Vector3d& p, const float* intensity, const CloudReadOptions& options,
                           LoadedCloud& out, const std::string& place);

/// Applies CloudReadOptions::skip_non_finite to one point. Returns true when the point is finite and
/// must be kept; false when it is non-finite and skipped (counted in `out`); an Error (prefixed by
/// place(), e.g. "a.csv:12: point 10: ") when it is non-finite and skipping is off. `place` is called only
/// then: formatting it for every point of a 10-million-point file costs seconds.
template <class Place>
Result<bool> keepFinite(const Eigen::Vector3d& p, const float* intensity, const CloudReadOptions& options,
                        LoadedCloud& out, const Place& place) {
  if (p.allFinite() && (intensity == nullptr || std::isfinite(*intensity))) return true;
  return keepNonFinite(p, intensity, options, out, place());
}

// Each parser fills `out.cloud`, `out.num_records` and the skip counts; the caller sets `format` and checks
// for an empty result.
[[nodiscard]] Status parsePcdCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                   LoadedCloud& out);
[[nodiscard]] Status parsePlyCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                   LoadedCloud& out);
[[nodiscard]] Status parseKittiCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                     LoadedCloud& out);
[[nodiscard]] Status parseUosCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                   LoadedCloud& out);
[[nodiscard]] Status parseTextCloud(std::string_view bytes, std::string_view source, const CloudReadOptions& options,
                                    LoadedCloud& out);

/// Binary little-endian PLY of a valid cloud with finite intensities; x y z as doubles when `double_xyz`.
std::string encodePly(const PointCloud& cloud, bool double_xyz);

}  // namespace tilam::io_detail

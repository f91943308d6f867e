#pragma once
// Internal PCD codec shared by the session-scan PCD functions (pcd.cpp) and the third-party cloud reader
// (cloud_readers.cpp): column decoding of any field set, error places, and the binary encoder with float or
// double coordinates. Not installed; not part of the public API.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/core/scan.h"
#include "tilam/io/pcd.h"

namespace tilam::io_detail {

/// Values of some fields of every point of a PCD, decoded to double.
struct PcdColumns {
  std::vector<std::size_t> fields;          ///< indices into PcdHeader::fields, as requested
  std::vector<std::vector<double>> values;  ///< values[k][i]: field fields[k] of point i
  std::vector<std::size_t> ascii_lines;     ///< ascii data: the line number of each point
};

/// Decodes the fields `fields` (indices into h.fields; each must have COUNT 1) of all h.points points.
/// `bytes` and `h` come from parsePcdHeader, so all sizes are already checked. Errors name the line (ascii:
/// wrong value count, a value that is not of the field's type, too many or too few lines) or the byte
/// offset (binary_compressed data that does not expand to the announced size).
Result<PcdColumns> decodePcdColumns(std::string_view bytes, std::string_view source, const PcdHeader& h,
                                    std::vector<std::size_t> fields);

/// The place of field `field` (an index into h.fields) of point `i`, as a message prefix:
/// "a.pcd:12: point 3: " (ascii), "a.pcd: byte 4711: point 3: " (binary) or "a.pcd: binary_compressed
/// point 3: ".
std::string pcdPlace(std::string_view source, const PcdHeader& h, const PcdColumns& columns, std::uint64_t i,
                     std::size_t field);

/// Coordinate type of an encoded PCD.
enum class PcdCoordinates { Float, Double };

/// The binary PCD of `cloud` (x y z as F4 or F8, then intensity F4, range/beam/turntable F4 and line I4
/// when `raw` is not empty, the labels as U1 field `label_field`, "true_ground" for scans; see pcd.h). `raw`
/// is empty or has one measurement per point. Errors name the point for a cloud that fails validate(),
/// values that do not fit a float, and cloud/raw attributes that disagree.
Result<std::string> encodePcd(const PointCloud& cloud, const std::vector<RawMeasurement>& raw,
                              PcdCoordinates coordinates, const char* label_field = "true_ground");

}  // namespace tilam::io_detail

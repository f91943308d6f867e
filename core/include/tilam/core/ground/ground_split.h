#pragma once
// The ground split of a cloud file, whatever it holds: one sensor-centred scan (classifyGround around the
// origin, ground_filter.h) or a map (classifyGroundInMap, map_ground.h), chosen by the user or detected.
//
// The detector: a single scan, seen from its sensor, is a range image -- every direction holds one surface, the
// first one the beam met. A map (merged scans, a survey, a synthetic grid) seen from its origin is not: points
// lie behind nearer points in the same direction (the far side of a trunk, ground another scan saw behind a
// tree or a crest, or, with the origin on the terrain, all the terrain in a rising direction). So: direction
// cells of cell_deg x cell_deg (azimuth x elevation) around the origin, each with its nearest range; a point
// is "behind" when its range exceeds behind_ratio x + behind_margin_m the nearest range of every cell of the
// 3 x 3 block around its own: a nearer surface covers its direction and all around it. A point just beside a
// depth edge (a pole in its cell, open background in the next) is not behind, so a scan has almost none (a
// few at the corners of edges, thin objects in front of far ones); a cloud with more than
// max_behind_fraction of its points behind is a map. Points within min_range_m of the origin (no direction)
// or farther than max_range_m (no sensor sees them) are not considered; a cloud with none considered (e.g. a
// georeferenced map, far from its origin) is a map. Linear: two passes over (at most max_points of) the points
// and a dense cell array.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/ground/map_ground.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam {

/// What a cloud is, for the ground split: one scan around a sensor at the origin, or a map.
enum class CloudKind { Scan, Map };

/// How to split a cloud: detect its kind, or use the scan or the map method as the user says.
enum class GroundMethod { Auto, Scan, Map };

/// "scan", "map"; "auto", "scan", "map".
const char* toString(CloudKind kind);
const char* toString(GroundMethod method);
/// The method named "auto", "scan" or "map"; nullopt otherwise.
std::optional<GroundMethod> groundMethodFromString(std::string_view name);

/// Every knob of detectCloudKind (see the file comment).
struct CloudKindSettings {
  double cell_deg = 0.5;         ///< direction cell, azimuth and elevation, degrees
  double behind_ratio = 1.5;     ///< "behind": range > behind_ratio x the cell's nearest + behind_margin_m
  double behind_margin_m = 0.5;  ///< ... so that noise on a near surface is never "behind"
  /// A scan has at most this fraction of its points behind: between the fractions measured on real and
  /// simulated scans and on merged maps seen from one of their sensors (README, ground separation).
  double max_behind_fraction = 0.005;
  double min_range_m = 0.01;  ///< points nearer to the origin have no direction
  double max_range_m = 1e5;   ///< points farther away are no scan's
  /// Larger clouds are looked at every k-th point (in input order), k the smallest that leaves at most this
  /// many: a subset of a scan is still a scan, and a map's 2 M points show what its 10 M show.
  std::size_t max_points = 2'000'000;

  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// The detector's verdict and its evidence.
struct CloudKindEvidence {
  CloudKind kind = CloudKind::Scan;
  double behind_fraction = 0.0;  ///< of the considered points
  std::size_t considered = 0;    ///< points looked at between min_range_m and max_range_m of the origin
};

/// Whether `cloud` (any frame; the question is about its origin) is one scan around a sensor at the origin
/// or a map. Errors: invalid settings, a cloud that fails PointCloud::validate(). Deterministic, thread-safe.
Result<CloudKindEvidence> detectCloudKind(const PointCloud& cloud, const CloudKindSettings& settings = {});

/// Everything splitGround needs.
struct GroundSplitSettings {
  GroundMethod method = GroundMethod::Auto;
  std::optional<double> sensor_height_m;  ///< scan method: the sensor height; estimated when not given
  GroundFilterSettings scan;              ///< the scan method's settings
  MapGroundSettings map;                  ///< the map method's settings
  CloudKindSettings detector;             ///< Auto's detector
};

/// A split and how it was made.
struct GroundSplit {
  std::vector<PointLabel> labels;             ///< per point, in input order
  CloudKind method = CloudKind::Scan;         ///< the method that made the labels
  std::optional<CloudKindEvidence> detected;  ///< set when GroundMethod::Auto chose the method
  double sensor_height_m = 0.0;               ///< scan method: the height used (0 for the map method)
  bool sensor_height_estimated = false;       ///< scan method: estimated from the cloud (not given)
};

/// Splits a cloud file's points: GroundMethod::Scan runs classifyGroundInSensorFrame (z up, the sensor at the
/// origin, its height given or estimated), Map runs classifyGroundInMap, Auto runs the one detectCloudKind
/// picks. Errors: those of the methods, the detector and estimateSensorHeight.
Result<GroundSplit> splitGround(const PointCloud& cloud, const GroundSplitSettings& settings = {});

/// One line for captions and logs, e.g. "map method (detected: 41% of the points lie behind nearer ones seen
/// from the origin)" or "scan method, sensor 1.73 m above the ground (estimated)".
std::string describe(const GroundSplit& split);

}  // namespace tilam

#pragma once
// Internal: building a labelled global map from scans (runPipeline, MapBuilder). Not public API.

#include <vector>

#include "tilam/core/point_cloud.h"

namespace tilam::core_detail {

/// The points (and intensities) of `cloud` whose label in `labels` (parallel to it) is `wanted`; with
/// `keep_line_label` their line and label too.
PointCloud selectLabel(const PointCloud& cloud, const std::vector<PointLabel>& labels, PointLabel wanted,
                       bool keep_line_label = false);

/// Appends `scan_W` to `map` with its ground split `labels` as label and `scan_index` as line. Intensity is kept
/// only while every appended scan has it.
void appendToMap(PointCloud& map, const PointCloud& scan_W, const std::vector<PointLabel>& labels, int scan_index);

/// Voxel deduplication (voxel_m > 0) of each class of `map` on its own, so that labels survive: the ground
/// voxels first, then the non-ground ones.
PointCloud deduplicate(const PointCloud& map, double voxel_m);

}  // namespace tilam::core_detail

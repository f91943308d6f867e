#pragma once
// Ground separation of a cloud that is not one sensor-centred scan (a merged map, a survey): no sensor origin,
// no scan lines, only the points in a z-up frame. A simple morphological filter on a grid of lowest points
// (after Pingel et al. 2013, SMRF):
//
//   1. The lowest z of every cell_size_m grid cell (empty cells have none). A lone low point, further below
//      the next lowest point of its cell than ground can be (limit_dz_m + limit_slope * cell_size_m; a
//      multipath return, a corrupt record), is skipped.
//   2. Progressive openings of that lowest surface with square windows of half-width w = 1, 2, ... cells up to
//      max_object_size_m / 2: a cell is an object (a crown, a roof, a car) when the opening of window w lowers
//      it by more than limit_dz_m + limit_slope * w * cell_size_m (terrain of slope limit_slope stays).
//   3. The ground surface: the lowest points of the cells that were never objects, the widest opening under
//      the objects; bilinear between cell centres.
//   4. A point is ground when it lies from limit_dz_m below that surface to limit_dz_m + the cell's rise above
//      it. The rise, half a cell times the surface's |gradient| along x plus along y (from the neighbouring
//      ground cells), is how far a cell's lowest point lies below its centre on a slope, hence how far the
//      bilinear surface lies below the ground.
//
// Cost: two passes over the points and O(cells x windows) on the grid (running min/max filters, van Herk /
// Gil-Werman, three comparisons per cell per pass), single-threaded, deterministic.

#include <vector>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam {

/// Every knob of classifyGroundInMap; the defaults are what `tilam ground --method map` and the inspector use.
struct MapGroundSettings {
  /// Edge of one grid cell, metres. The surface is sampled once per cell: 1 m resolves a trunk or a post as
  /// one raised cell among ground cells and keeps a cell's own rise on a 20 deg slope (0.36) to 0.36 m.
  double cell_size_m = 1.0;
  /// Widest object without ground under it that is removed (a roof, a dense crown), metres: the largest
  /// opening window. Larger ones stay "ground" (their lowest points form a plateau).
  double max_object_size_m = 20.0;
  /// Steepest terrain that stays ground, rise over run (0.5 = 27 deg), as limit_slope of the scan filter.
  double limit_slope = 0.5;
  /// Height band of a ground point around the surface, and the least height of an object above it, metres.
  double limit_dz_m = 0.3;
  /// Most grid cells allowed (the x-y extent over cell_size_m squared; 1e7: 3.2 km x 3.2 km at 1 m, about
  /// 0.3 GB of grids); more is an error that names the extent, e.g. a cloud with one absurd coordinate.
  double max_cells = 1.0e7;

  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// Labels every point of `cloud` (z up, any origin) Ground or NonGround, in input order, with the method of the
/// file comment. Errors: invalid settings, a cloud that fails PointCloud::validate(), an x-y extent of more
/// than max_cells cells (named, with the extent). An empty cloud gives an empty vector. Thread-safe.
Result<std::vector<PointLabel>> classifyGroundInMap(const PointCloud& cloud, const MapGroundSettings& settings = {});

}  // namespace tilam

#pragma once
// Terrain models exported for GIS and image tools (the batch side of the GUI's export menu, `tilam export`).
//
// Height TIFF. A surface model's node heights as a single-channel 32-bit float TIFF (libtiff,
// uncompressed): pixel = (float) height_m of the node, NaN for uncovered nodes; measured and filled nodes alike
// (the JSON of terrain_store.h says which is which). North up, as the PNG images of terrain_store.h: image
// row r is grid row j = ny - 1 - r, column c is i, so pixel (r, c) is the node at
//     x = origin_W.x + cell_size_m * c,  y = origin_W.y + cell_size_m * (ny - 1 - r)   (metres, frame W).
//
// Georeferencing. The TIFF is a plain baseline TIFF without GeoTIFF tags, so it carries no placement
// itself. Beside it goes an ESRI world file <stem>.tfw (read by GDAL and QGIS): six lines, pixel size in x,
// two rotation terms (0), minus the pixel size in y, and x, y of the centre of the top-left pixel -- that is,
// of node (0, ny - 1), since pixel centres are the nodes. The coordinates are those of the session's world
// frame W (metres), not of a map projection. The terrain JSON (writeTerrainModel) carries the same grid as
// grid.origin_W and grid.cell_size_m.
//
// Writes are atomic per file (atomic_file.h), the world file first and the TIFF last; a failed write leaves an
// existing TIFF untouched. Thread-safe.

#include <filesystem>

#include "tilam/core/result.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam {

/// The world file written beside a height TIFF: <stem>.tfw in its directory.
std::filesystem::path terrainWorldFilePath(const std::filesystem::path& tiff_path);

/// Writes the height grid of `model` as a 32-bit float TIFF at `tiff_path` (.tif or .tiff) and its world file
/// (terrainWorldFilePath). Errors name the file: another extension, an encoder or write failure.
[[nodiscard]] Status writeTerrainHeightTiff(const std::filesystem::path& tiff_path, const SurfaceTerrainModel& model);

}  // namespace tilam

#pragma once
// Terrain models on disk (docs/method.md §Terrain models, docs/architecture.md §Formats: results/<method>/terrain/):
// one versioned JSON file per model, format "tilam-terrain", format_version 1, "kind" "surface" or "paper". Units m and
// rad; angles in the convention of rotation.h (positive pitch nose down).
//
// surface   settings, footprint, grid (origin_W, cell_size_m, nx, ny) and per node, as ny rows (j = 0 south to
//           ny - 1 north) of nx values (i = 0 west to nx - 1 east): state (one string per row, a character per
//           node: 'm' measured, 'f' filled, 'u' uncovered), height_m, fit_rms_m, point_count,
//           height_sigma_m, slope_sigma_rad. Heights are written with round-trip precision, so a model read
//           back predicts exactly what the written one did. Beside it, for viewing only (the reader does not
//           need them): <stem>.png, a 16-bit grey height map, height_m = offset_m + scale_m * value with
//           value 0 for uncovered nodes (offset and scale in the JSON's "images"), and <stem>-slope.png, an
//           8-bit colour slope map (green 0 deg, yellow, red at max_slope_deg and steeper, black uncovered).
//           Both images have north up: image row r is grid row j = ny - 1 - r, column c is i.
// paper     settings, footprint, the three lines h1 (theta of x), h2 (alpha of y), h3 (phi of z) and the
//           triangles (corners A, B, C in W, path_s_m, theta_rad, alpha_rad, phi_rad).
//
// The robot's laser mount T_B_L is not part of a terrain model; read models have the identity there.
//
// Writes are atomic per file (atomic_file.h). A surface model writes the two images first and the JSON last,
// so the JSON on disk is always complete and consistent; a failed write leaves an existing JSON untouched (it
// may leave the new images beside it). Readers are strict: unknown or missing keys, wrong types and sizes are
// errors naming the file, the line and the JSON path ("terrain/000.json:7: grid.nx: expected an integer in
// [2, 1000000], found string \"x\""). Thread-safe.

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "tilam/core/result.h"
#include "tilam/core/terrain/observability.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {

/// The images written beside a surface model's JSON file: <stem>.png and <stem>-slope.png in its directory.
struct TerrainImagePaths {
  std::filesystem::path height_png;
  std::filesystem::path slope_png;
};
TerrainImagePaths terrainImagePaths(const std::filesystem::path& json_path);

/// The top of the slope colour scale, degrees, in the slope image (red here and steeper) and in the inspector's
/// terrain view, so that both show a slope in the same place of their ramps. 20 deg spreads the slopes a
/// ground robot drives (the simulated worlds stay under 15 deg by construction) over the whole ramp.
constexpr double kSlopeColorScaleMaxDeg = 20.0;

/// Writes a surface model: the JSON at json_path and the two images of terrainImagePaths(json_path).
[[nodiscard]] Status writeTerrainModel(const std::filesystem::path& json_path, const SurfaceTerrainModel& model);
/// Writes a paper model (JSON only).
[[nodiscard]] Status writeTerrainModel(const std::filesystem::path& json_path, const PaperTerrainModel& model);

/// Reads a surface model written by writeTerrainModel.
Result<SurfaceTerrainModel> readSurfaceTerrainModel(const std::filesystem::path& json_path);
/// Reads a paper model written by writeTerrainModel.
Result<PaperTerrainModel> readPaperTerrainModel(const std::filesystem::path& json_path);
/// Reads either kind, by the file's "kind".
Result<std::shared_ptr<const TerrainModel>> readTerrainModel(const std::filesystem::path& json_path);
/// readTerrainModel over the JSON text of a file; `source` names it in messages.
Result<std::shared_ptr<const TerrainModel>> parseTerrainModel(std::string_view json_text, std::string_view source);

/// An observability map (core/terrain/observability.h) as JSON, format "tilam-observability-map", version 1: the
/// grid (origin_W, cell_size_m, nx, ny, headings_sampled) and per field (heading_rad, along_information,
/// across_information, min_eigenvalue, worst_along_information, best_along_information; information in 1/m^2) ny
/// rows (j = 0 south) of nx values, null where the footprint is not covered. For viewing (a GUI colours it); there
/// is no reader yet.
std::string formatObservabilityMapJson(const ObservabilityMap& map);
/// Writes it atomically.
[[nodiscard]] Status writeObservabilityMap(const std::filesystem::path& json_path, const ObservabilityMap& map);

}  // namespace tilam

#include "tilam/io/terrain_export.h"

#include <cctype>
#include <limits>
#include <optional>
#include <string>

#include "terrain_image.h"
#include "text.h"
#include "tilam/io/atomic_file.h"

namespace tilam {

std::filesystem::path terrainWorldFilePath(const std::filesystem::path& tiff_path) {
  return tiff_path.parent_path() / (tiff_path.stem().string() + ".tfw");
}

Status writeTerrainHeightTiff(const std::filesystem::path& tiff_path, const SurfaceTerrainModel& model) {
  std::string ext = tiff_path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".tif" && ext != ".tiff")
    return Error(tiff_path.string() + ": a height TIFF needs the extension .tif or .tiff");
  const SurfaceTerrainGrid& grid = model.grid();
  const io_detail::Raster<float> image = io_detail::northUpImage<float>(
      grid, std::numeric_limits<float>::quiet_NaN(), [&](int i, int j) -> std::optional<float> {
        const std::size_t k = grid.index(i, j);
        if (grid.state[k] == TerrainNodeState::Uncovered) return std::nullopt;
        return static_cast<float>(grid.height_m[k]);
      });
  auto tiff = io_detail::encodeFloatTiff(image, tiff_path);
  if (!tiff) return tiff.error();

  // ESRI world file: A, D, B, E, C, F (x' = A c + B r + C, y' = D c + E r + F, (c, r) the pixel).
  const Eigen::Vector2d top_left = grid.nodePosition(0, grid.ny - 1);
  std::string world;
  for (const double v : {grid.cell_size_m, 0.0, 0.0, -grid.cell_size_m, top_left.x(), top_left.y()}) {
    io_detail::appendDouble(world, v);
    world += '\n';
  }
  TILAM_RETURN_IF_ERROR(writeFileAtomically(terrainWorldFilePath(tiff_path), world));
  return writeFileAtomically(tiff_path, *tiff);
}

}  // namespace tilam

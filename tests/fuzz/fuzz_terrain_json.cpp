// Terrain model JSON (surface and paper): parseTerrainModel. A model that parses predicts finite values at the
// places it covers (queried at its grid nodes or triangle corners, at four headings).

#include <cmath>
#include <vector>

#include "fuzz_check.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/io/terrain_store.h"

namespace {

// A few places inside the model: grid nodes (at most 16) or triangle corners (at most 16).
std::vector<Eigen::Vector3d> queryPoints(const tilam::TerrainModel& model) {
  std::vector<Eigen::Vector3d> points;
  if (const auto* surface = dynamic_cast<const tilam::SurfaceTerrainModel*>(&model)) {
    const tilam::SurfaceTerrainGrid& g = surface->grid();
    for (int j = 0; j < g.ny && j < 4; ++j)
      for (int i = 0; i < g.nx && i < 4; ++i)
        points.emplace_back(g.origin_W.x() + g.cell_size_m * (i + 0.5), g.origin_W.y() + g.cell_size_m * (j + 0.5),
                            0.0);
  } else if (const auto* paper = dynamic_cast<const tilam::PaperTerrainModel*>(&model)) {
    for (const tilam::PaperTriangle& t : paper->triangles()) {
      if (points.size() >= 16) break;
      points.push_back((t.A_W + t.B_W + t.C_W) / 3.0);
    }
  }
  return points;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  constexpr std::string_view kSource = "fuzz/terrain.json";
  fuzz::requireContract(parseTerrainModel(fuzz::bytesOf(data, size), kSource), kSource,
                        [](const std::shared_ptr<const TerrainModel>& model) {
                          fuzz::require(model != nullptr, "a parsed terrain model is null");
                          for (const Eigen::Vector3d& p : queryPoints(*model))
                            for (const double yaw : {0.0, 1.0, -2.0, 3.0}) {
                              const std::optional<TerrainPrediction> q = model->predict(p, yaw);
                              if (!q) continue;
                              fuzz::require(std::isfinite(q->attitude.yaw_rad) &&
                                                std::isfinite(q->attitude.pitch_rad) &&
                                                std::isfinite(q->attitude.roll_rad) && std::isfinite(q->z_m),
                                            "a prediction is not finite");
                            }
                        });
  return 0;
}

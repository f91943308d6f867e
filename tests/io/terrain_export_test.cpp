// Terrain height TIFF: read back with OpenCV, every node against the model's grid; the world file against the
// grid's placement; atomic writes.

#include "tilam/io/terrain_export.h"

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.h"

namespace tilam {
namespace {

using test::freshDir;
using test::listDir;
using test::readText;
using test::writeText;

// A bowl with a hole: z = 0.02 (x² + y²) - 1.5 over x in [3, 13], y in [-4, 2], no points within 2 m of (8, -1)
// -- measured, filled and uncovered nodes, and a grid origin away from zero.
SurfaceTerrainModel bowlModel() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(3.0, 13.0), uy(-4.0, 2.0);
  PointCloud cloud;
  for (int k = 0; k < 12000; ++k) {
    const double x = ux(rng), y = uy(rng);
    if (std::hypot(x - 8.0, y + 1.0) < 2.0) continue;
    cloud.points.emplace_back(x, y, 0.02 * (x * x + y * y) - 1.5);
  }
  SurfaceTerrainSettings settings;
  settings.max_fill_distance_m = 1.0;  // the hole stays partly uncovered
  auto model = SurfaceTerrainModel::build(cloud, RobotGeometry{}, settings);
  if (!model) throw std::runtime_error(model.message());
  return std::move(model).value();
}

TEST(TerrainExport, TiffHoldsEveryNodeHeightAsFloatAndNanWhereUncovered) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = bowlModel();
  ASSERT_GT(model.countNodes(TerrainNodeState::Measured), 0u);
  ASSERT_GT(model.countNodes(TerrainNodeState::Filled), 0u);
  ASSERT_GT(model.countNodes(TerrainNodeState::Uncovered), 0u);
  ASSERT_TRUE(writeTerrainHeightTiff(dir / "000.tif", model));
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"000.tfw", "000.tif"}));

  const cv::Mat tiff = cv::imread((dir / "000.tif").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(tiff.empty());
  const SurfaceTerrainGrid& grid = model.grid();
  ASSERT_EQ(tiff.type(), CV_32FC1);
  ASSERT_EQ(tiff.rows, grid.ny);
  ASSERT_EQ(tiff.cols, grid.nx);
  std::size_t nan = 0;
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t k = grid.index(i, j);
      const float value = tiff.at<float>(grid.ny - 1 - j, i);  // north up
      if (grid.state[k] == TerrainNodeState::Uncovered) {
        EXPECT_TRUE(std::isnan(value)) << i << ", " << j << ": " << value;
        ++nan;
      } else {
        EXPECT_EQ(value, static_cast<float>(grid.height_m[k])) << i << ", " << j;
      }
    }
  }
  EXPECT_EQ(nan, model.countNodes(TerrainNodeState::Uncovered));
}

TEST(TerrainExport, WorldFilePlacesThePixelCentresOnTheNodes) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = bowlModel();
  ASSERT_TRUE(writeTerrainHeightTiff(dir / "t.tiff", model));
  EXPECT_EQ(terrainWorldFilePath(dir / "t.tiff"), dir / "t.tfw");
  std::istringstream in(readText(dir / "t.tfw"));
  double A, D, B, E, C, F;
  ASSERT_TRUE(in >> A >> D >> B >> E >> C >> F);
  const SurfaceTerrainGrid& grid = model.grid();
  // Pixel (c, r) -> (A c + B r + C, D c + E r + F) must be node (i = c, j = ny - 1 - r), for every corner.
  for (const auto& [c, r] :
       std::vector<std::pair<int, int>>{{0, 0}, {grid.nx - 1, 0}, {0, grid.ny - 1}, {grid.nx - 1, grid.ny - 1}}) {
    const Eigen::Vector2d node = grid.nodePosition(c, grid.ny - 1 - r);
    EXPECT_NEAR(A * c + B * r + C, node.x(), 1e-12) << c << ", " << r;
    EXPECT_NEAR(D * c + E * r + F, node.y(), 1e-12) << c << ", " << r;
  }
  EXPECT_EQ(A, grid.cell_size_m);
  EXPECT_EQ(E, -grid.cell_size_m);
  EXPECT_EQ(B, 0.0);
  EXPECT_EQ(D, 0.0);
}

TEST(TerrainExport, OtherExtensionsAndFailedWritesLeaveExistingFilesIntact) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = bowlModel();
  const Status png = writeTerrainHeightTiff(dir / "t.png", model);
  ASSERT_FALSE(png);
  EXPECT_EQ(png.message(), (dir / "t.png").string() + ": a height TIFF needs the extension .tif or .tiff");

  writeText(dir / "t.tif", "old");
  // The world file cannot be written (its path is a directory): the TIFF is not replaced.
  std::filesystem::create_directory(dir / "t.tfw");
  const Status failed = writeTerrainHeightTiff(dir / "t.tif", model);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.message().find("t.tfw"), std::string::npos) << failed.message();
  EXPECT_EQ(readText(dir / "t.tif"), "old");
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"t.tfw", "t.tif"}));

  const Status no_dir = writeTerrainHeightTiff(dir / "missing" / "t.tif", model);
  ASSERT_FALSE(no_dir);
  EXPECT_NE(no_dir.message().find("missing"), std::string::npos) << no_dir.message();
}

}  // namespace
}  // namespace tilam

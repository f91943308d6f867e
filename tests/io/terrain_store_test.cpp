// Terrain models on disk: exact round trips, the images as OpenCV reads them, strict errors that name the file,
// and atomic writes.

#include "tilam/io/terrain_store.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.h"

namespace tilam {
namespace {

using test::freshDir;
using test::listDir;
using test::readText;
using test::writeText;

/// Ground points on z = 0.3 sin(x/3) cos(y/3) + 0.1 x - 0.05 y over [-6, 6]² without a disc of radius 2.5 m at
/// (2, 1): the model then has measured, filled and uncovered nodes.
PointCloud wavyGround(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  std::normal_distribution<double> noise(0.0, 0.002);
  PointCloud cloud;
  for (int k = 0; k < 15000; ++k) {
    const double x = u(rng), y = u(rng);
    if (std::hypot(x - 2.0, y - 1.0) < 2.5) continue;
    cloud.points.emplace_back(x, y, 0.3 * std::sin(x / 3) * std::cos(y / 3) + 0.1 * x - 0.05 * y + noise(rng));
  }
  return cloud;
}

SurfaceTerrainModel surfaceModel() {
  auto model = SurfaceTerrainModel::build(wavyGround(5), RobotGeometry{}, SurfaceTerrainSettings{});
  if (!model) throw std::runtime_error(model.message());
  return std::move(model).value();
}

PaperTerrainModel paperModel() {
  std::vector<Eigen::Vector2d> path;
  for (int k = 0; k <= 20; ++k) path.emplace_back(-5.0 + 0.5 * k, 0.1 * std::sin(0.3 * k));
  auto model = PaperTerrainModel::build(wavyGround(6), path, RobotGeometry{}, PaperTerrainSettings{});
  if (!model) throw std::runtime_error(model.message());
  return std::move(model).value();
}

void expectSamePredictions(const TerrainModel& a, const TerrainModel& b) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-5.0, 5.0), yaw(-M_PI, M_PI);
  int compared = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.1 * u(rng));
    const double heading = yaw(rng);
    const auto pa = a.predict(p, heading), pb = b.predict(p, heading);
    ASSERT_EQ(pa.has_value(), pb.has_value());
    if (!pa) continue;
    ++compared;
    EXPECT_EQ(pa->has_yaw, pb->has_yaw);
    EXPECT_EQ(pa->has_height, pb->has_height);
    EXPECT_EQ(pa->attitude.yaw_rad, pb->attitude.yaw_rad);
    EXPECT_EQ(pa->attitude.pitch_rad, pb->attitude.pitch_rad);
    EXPECT_EQ(pa->attitude.roll_rad, pb->attitude.roll_rad);
    EXPECT_EQ(pa->z_m, pb->z_m);
    EXPECT_EQ(pa->jacobian, pb->jacobian);
    EXPECT_EQ(pa->sigma, pb->sigma);
  }
  EXPECT_GT(compared, 20);
}

nlohmann::json readJson(const std::filesystem::path& path) { return nlohmann::json::parse(readText(path)); }

TEST(TerrainStore, SurfaceModelRoundTripsExactly) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = surfaceModel();
  ASSERT_GT(model.countNodes(TerrainNodeState::Measured), 0u);
  ASSERT_GT(model.countNodes(TerrainNodeState::Filled), 0u);
  ASSERT_GT(model.countNodes(TerrainNodeState::Uncovered), 0u);
  ASSERT_TRUE(writeTerrainModel(dir / "000.json", model).isOk());
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"000-slope.png", "000.json", "000.png"}));

  const auto read = readSurfaceTerrainModel(dir / "000.json");
  ASSERT_TRUE(read) << read.message();
  const SurfaceTerrainGrid &a = model.grid(), &b = read->grid();
  EXPECT_EQ(a.origin_W, b.origin_W);
  EXPECT_EQ(a.cell_size_m, b.cell_size_m);
  EXPECT_EQ(a.nx, b.nx);
  EXPECT_EQ(a.ny, b.ny);
  EXPECT_EQ(a.height_m, b.height_m);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.fit_rms_m, b.fit_rms_m);
  EXPECT_EQ(a.point_count, b.point_count);
  EXPECT_EQ(a.height_sigma_m, b.height_sigma_m);
  EXPECT_EQ(a.slope_sigma_rad, b.slope_sigma_rad);
  EXPECT_EQ(read->settings().fit_radius_m, model.settings().fit_radius_m);
  EXPECT_EQ(read->settings().max_grid_nodes, model.settings().max_grid_nodes);
  EXPECT_EQ(read->robot().footprint_width_m, model.robot().footprint_width_m);
  expectSamePredictions(model, *read);

  const auto any = readTerrainModel(dir / "000.json");
  ASSERT_TRUE(any) << any.message();
  EXPECT_EQ((*any)->kind(), "surface");
  expectSamePredictions(model, **any);

  const nlohmann::json j = readJson(dir / "000.json");
  EXPECT_EQ(j["format"], "tilam-terrain");
  EXPECT_EQ(j["format_version"], 1);
  EXPECT_EQ(j["kind"], "surface");
  EXPECT_EQ(j["units"]["length"], "m");
}

TEST(TerrainStore, PaperModelRoundTripsExactly) {
  const auto dir = freshDir();
  const PaperTerrainModel model = paperModel();
  ASSERT_TRUE(writeTerrainModel(dir / "paper.json", model).isOk());
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"paper.json"}));
  const auto read = readPaperTerrainModel(dir / "paper.json");
  ASSERT_TRUE(read) << read.message();
  ASSERT_EQ(read->triangles().size(), model.triangles().size());
  for (std::size_t k = 0; k < model.triangles().size(); ++k) {
    const PaperTriangle &a = model.triangles()[k], &b = read->triangles()[k];
    EXPECT_EQ(a.A_W, b.A_W);
    EXPECT_EQ(a.B_W, b.B_W);
    EXPECT_EQ(a.C_W, b.C_W);
    EXPECT_EQ(a.path_s_m, b.path_s_m);
    EXPECT_EQ(a.theta_rad, b.theta_rad);
    EXPECT_EQ(a.alpha_rad, b.alpha_rad);
    EXPECT_EQ(a.phi_rad, b.phi_rad);
  }
  for (const auto& [a, b] : {std::pair{model.h1(), read->h1()}, {model.h2(), read->h2()}, {model.h3(), read->h3()}}) {
    EXPECT_EQ(a.slope, b.slope);
    EXPECT_EQ(a.intercept, b.intercept);
    EXPECT_EQ(a.sigma, b.sigma);
    EXPECT_EQ(a.count, b.count);
    EXPECT_EQ(a.regressor_min, b.regressor_min);
    EXPECT_EQ(a.regressor_max, b.regressor_max);
    EXPECT_EQ(a.constant, b.constant);
  }
  EXPECT_EQ(read->settings().corner_radius_m, model.settings().corner_radius_m);
  expectSamePredictions(model, *read);
  const auto any = readTerrainModel(dir / "paper.json");
  ASSERT_TRUE(any) << any.message();
  EXPECT_EQ((*any)->kind(), "paper");
}

TEST(TerrainStore, ParseTerrainModelReadsTheTextOfEitherKind) {
  const auto dir = freshDir();
  const SurfaceTerrainModel surface = surfaceModel();
  const PaperTerrainModel paper = paperModel();
  ASSERT_TRUE(writeTerrainModel(dir / "surface.json", surface).isOk());
  ASSERT_TRUE(writeTerrainModel(dir / "paper.json", paper).isOk());
  const auto s = parseTerrainModel(readText(dir / "surface.json"), "mem/surface.json");
  ASSERT_TRUE(s) << s.message();
  EXPECT_EQ((*s)->kind(), "surface");
  expectSamePredictions(surface, **s);
  const auto p = parseTerrainModel(readText(dir / "paper.json"), "mem/paper.json");
  ASSERT_TRUE(p) << p.message();
  EXPECT_EQ((*p)->kind(), "paper");
  expectSamePredictions(paper, **p);
  const auto bad = parseTerrainModel("{\"format\": \"tilam-terrain\"}", "mem/bad.json");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.message().rfind("mem/bad.json:", 0), 0u) << bad.message();
}

TEST(TerrainStore, HeightPngDecodesToTheNodeHeights) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = surfaceModel();
  ASSERT_TRUE(writeTerrainModel(dir / "t.json", model).isOk());
  const cv::Mat png = cv::imread((dir / "t.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(png.empty());
  const SurfaceTerrainGrid& grid = model.grid();
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.rows, grid.ny);
  ASSERT_EQ(png.cols, grid.nx);
  const nlohmann::json image = readJson(dir / "t.json")["images"]["height"];
  EXPECT_EQ(image["file"], "t.png");
  const double offset = image["offset_m"], scale = image["scale_m"];
  EXPECT_GT(scale, 0.0);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t k = grid.index(i, j);
      const int value = png.at<std::uint16_t>(grid.ny - 1 - j, i);  // north up
      if (grid.state[k] == TerrainNodeState::Uncovered) {
        EXPECT_EQ(value, 0) << i << ", " << j;
      } else {
        EXPECT_GE(value, 1);
        EXPECT_NEAR(offset + scale * value, grid.height_m[k], 0.5 * scale * (1 + 1e-9)) << i << ", " << j;
      }
    }
  }
}

TEST(TerrainStore, SlopePngShowsTheSlopeRamp) {
  // A 12 deg plane: every covered node is t = 12/20 of the way from green to red: (B, G, R) = (0, 204, 255).
  ASSERT_EQ(kSlopeColorScaleMaxDeg, 20.0) << "the expected colour below is for a 20 deg scale";
  const auto dir = freshDir();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  PointCloud cloud;
  for (int k = 0; k < 5000; ++k) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, std::tan(12.0 * M_PI / 180.0) * y);
  }
  const auto model = SurfaceTerrainModel::build(cloud, RobotGeometry{}, SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  ASSERT_TRUE(writeTerrainModel(dir / "plane.json", *model).isOk());
  EXPECT_EQ(readJson(dir / "plane.json")["images"]["slope"]["max_slope_deg"], kSlopeColorScaleMaxDeg);
  const cv::Mat png = cv::imread((dir / "plane-slope.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(png.empty());
  const SurfaceTerrainGrid& grid = model->grid();
  ASSERT_EQ(png.type(), CV_8UC3);
  ASSERT_EQ(png.rows, grid.ny);
  ASSERT_EQ(png.cols, grid.nx);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const cv::Vec3b bgr = png.at<cv::Vec3b>(grid.ny - 1 - j, i);
      if (grid.state[grid.index(i, j)] == TerrainNodeState::Uncovered) {
        EXPECT_EQ(bgr, cv::Vec3b(0, 0, 0));
      } else {
        EXPECT_EQ(bgr, cv::Vec3b(0, 204, 255)) << i << ", " << j;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Strict reading

/// The file with `from` replaced by `to` (once; the test fails when `from` is absent).
void edit(const std::filesystem::path& path, const std::string& from, const std::string& to) {
  std::string text = readText(path);
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  writeText(path, text);
}

void expectReadError(const std::filesystem::path& path, const std::string& needle) {
  const auto r = readSurfaceTerrainModel(path);
  ASSERT_FALSE(r) << needle;
  EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
}

TEST(TerrainStore, TruncatedOrBadFilesAreErrorsNamingTheFileAndThePlace) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = surfaceModel();
  const auto path = dir / "t.json";
  ASSERT_TRUE(writeTerrainModel(path, model).isOk());
  const std::string good = readText(path);

  writeText(path, good.substr(0, good.size() / 2));
  expectReadError(path, "t.json:");

  const std::string nx = "\"nx\": " + std::to_string(model.grid().nx);
  writeText(path, good);
  edit(path, nx, "\"nx\": \"x\"");
  expectReadError(path, "grid.nx: expected an integer");

  writeText(path, good);
  edit(path, nx, "\"nx\": " + std::to_string(model.grid().nx + 1));
  expectReadError(path, "nodes.height_m[0]: expected an array of");

  writeText(path, good);
  edit(path, "\"fit_radius_m\": ", "\"fit_radius\": ");
  expectReadError(path, "unknown key 'fit_radius'");

  writeText(path, good);
  edit(path, "\"format_version\": 1", "\"format_version\": 2");
  expectReadError(path, "format_version is 2");

  writeText(path, good);
  edit(path, "\"state\": [\n      \"", "\"state\": [\n      \"x");
  expectReadError(path, "nodes.state[0]");

  writeText(path, good);
  edit(path, "\"cell_size_m\": 0.5,", "\"cell_size_m\": -0.5,");
  expectReadError(path, "cell_size_m");

  writeText(path, good);
  edit(path, "\"kind\": \"surface\"", "\"kind\": \"paper\"");
  expectReadError(path, "kind is \"paper\"");

  writeText(path, "[1, 2]");
  expectReadError(path, "expected an object");

  const auto missing = readSurfaceTerrainModel(dir / "nothing.json");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("nothing.json"), std::string::npos) << missing.message();
}

TEST(TerrainStore, BadPaperFilesAreErrorsNamingTheFile) {
  const auto dir = freshDir();
  const auto path = dir / "p.json";
  ASSERT_TRUE(writeTerrainModel(path, paperModel()).isOk());
  const std::string good = readText(path);
  const auto fails = [&](const std::string& needle) {
    const auto r = readPaperTerrainModel(path);
    ASSERT_FALSE(r) << needle;
    EXPECT_NE(r.message().find(path.string()), std::string::npos) << r.message();
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  edit(path, "\"constant\": false", "\"constant\": 1");
  fails("h1.constant: expected true or false");
  writeText(path, good);
  edit(path, "\"A_W\": [", "\"A_W\": [1, ");
  fails("triangles[0].A_W: expected an array of 3 values");
  writeText(path, good);
  edit(path, "\"triangles\": [", "\"triangles\": [], \"old\": [");
  fails("unknown key 'old'");
  writeText(path, good);
  edit(path, "\"kind\": \"paper\"", "\"kind\": \"surface\"");
  fails("kind is \"surface\"");
}

// ---------------------------------------------------------------------------------------------------------
// Atomic writes

TEST(TerrainStore, FailedWriteLeavesTheExistingJsonUntouchedAndNoTempFiles) {
  const auto dir = freshDir();
  const SurfaceTerrainModel model = surfaceModel();
  const auto path = dir / "t.json";
  ASSERT_TRUE(writeTerrainModel(path, model).isOk());
  const std::string before = readText(path);

  // The height image cannot be replaced (its path is now a directory): the write fails before the JSON.
  std::filesystem::remove(dir / "t.png");
  std::filesystem::create_directory(dir / "t.png");
  const PaperTerrainModel other_kind = paperModel();
  const auto other = SurfaceTerrainModel::build(wavyGround(77), RobotGeometry{}, SurfaceTerrainSettings{});
  ASSERT_TRUE(other) << other.message();
  const Status failed = writeTerrainModel(path, *other);
  ASSERT_FALSE(failed.isOk());
  EXPECT_NE(failed.message().find("t.png"), std::string::npos) << failed.message();
  EXPECT_EQ(readText(path), before);
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"t-slope.png", "t.json", "t.png"}));

  // The JSON path itself is a directory.
  std::filesystem::create_directory(dir / "d.json");
  const Status on_directory = writeTerrainModel(dir / "d.json", other_kind);
  ASSERT_FALSE(on_directory.isOk());
  EXPECT_NE(on_directory.message().find("d.json"), std::string::npos) << on_directory.message();
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"d.json", "t-slope.png", "t.json", "t.png"}));
  EXPECT_TRUE(std::filesystem::is_empty(dir / "d.json"));

  // A missing directory.
  const Status no_dir = writeTerrainModel(dir / "missing" / "t.json", model);
  ASSERT_FALSE(no_dir.isOk());
  EXPECT_NE(no_dir.message().find("missing"), std::string::npos) << no_dir.message();
}

}  // namespace
}  // namespace tilam

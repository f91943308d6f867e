// Terrain models <-> tilam-terrain JSON files and their images: the one place where the JSON mapping of the
// terrain models and their settings lives (layout in terrain_store.h).

#include "tilam/io/terrain_store.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "json_document.h"
#include "terrain_image.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

using io_detail::formatJson;
using io_detail::JsonDocument;
using io_detail::JsonLayout;
using io_detail::ObjectReader;

// Rows of numbers and triangle records on one line each; long rows of state strings one string per line.
constexpr JsonLayout kTerrainLayout{100, true, true};
using nlohmann::json;
using nlohmann::ordered_json;

constexpr const char* kFormatName = "tilam-terrain";
constexpr int kFormatVersion = 1;
constexpr const char* kEulerConvention = "ZYX yaw-pitch-roll, R_W_B = Rz(yaw) Ry(pitch) Rx(roll)";
constexpr const char* kPitchConvention = "positive nose down";
constexpr const char* kGridConvention =
    "node (i, j) at origin_W + cell_size_m * (i, j); per-node arrays are ny rows (j = 0 south .. ny - 1 north) "
    "of nx values (i = 0 west .. nx - 1 east); state: 'm' measured, 'f' filled, 'u' uncovered";
constexpr const char* kHeightEncoding =
    "16-bit grey: height_m = offset_m + scale_m * value, value 0 = uncovered; image row r is grid row ny - 1 - r "
    "(north up), column c is i";
constexpr const char* kSlopeEncoding =
    "8-bit colour: green 0 deg, yellow, red at max_slope_deg and steeper, black uncovered; rows and columns as the "
    "height image";
// Largest grid side a reader accepts (the model's own limit is max_grid_nodes).
constexpr std::int64_t kMaxGridSide = 1000000;

ordered_json header(const char* kind, const RobotGeometry& robot) {
  ordered_json j;
  j["format"] = kFormatName;
  j["format_version"] = kFormatVersion;
  j["kind"] = kind;
  j["units"] = ordered_json{{"length", "m"}, {"angle", "rad"}};
  j["conventions"] = ordered_json{{"euler", kEulerConvention}, {"pitch", kPitchConvention}};
  j["robot"] =
      ordered_json{{"footprint_length_m", robot.footprint_length_m}, {"footprint_width_m", robot.footprint_width_m}};
  return j;
}

ordered_json toJson(const SurfaceTerrainSettings& s) {
  return ordered_json{{"cell_size_m", s.cell_size_m},
                      {"fit_radius_m", s.fit_radius_m},
                      {"fit_degree", s.fit_degree},
                      {"min_points_per_fit", s.min_points_per_fit},
                      {"min_fit_spread_fraction", s.min_fit_spread_fraction},
                      {"robust_iterations", s.robust_iterations},
                      {"robust_scale_floor_m", s.robust_scale_floor_m},
                      {"max_fill_distance_m", s.max_fill_distance_m},
                      {"fill_slope_sigma_rad", s.fill_slope_sigma_rad},
                      {"base_height_above_ground_m", s.base_height_above_ground_m},
                      {"max_grid_nodes", s.max_grid_nodes}};
}

ordered_json toJson(const PaperTerrainSettings& s) {
  return ordered_json{{"step_m", s.step_m},
                      {"corner_radius_m", s.corner_radius_m},
                      {"min_points_per_corner", s.min_points_per_corner},
                      {"min_fit_spread_fraction", s.min_fit_spread_fraction},
                      {"robust_iterations", s.robust_iterations},
                      {"robust_scale_floor_m", s.robust_scale_floor_m},
                      {"min_triangles", s.min_triangles},
                      {"min_regressor_std_m", s.min_regressor_std_m},
                      {"max_distance_from_path_m", s.max_distance_from_path_m},
                      {"base_height_above_ground_m", s.base_height_above_ground_m}};
}

ordered_json toJson(const PaperLinearFit& f, const char* value, const char* regressor) {
  return ordered_json{{"value", value},
                      {"regressor", regressor},
                      {"slope", f.slope},
                      {"intercept", f.intercept},
                      {"sigma", f.sigma},
                      {"count", f.count},
                      {"regressor_min", f.regressor_min},
                      {"regressor_max", f.regressor_max},
                      {"constant", f.constant}};
}

ordered_json vec(const Eigen::Vector3d& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }

char stateChar(TerrainNodeState s) {
  switch (s) {
    case TerrainNodeState::Measured:
      return 'm';
    case TerrainNodeState::Filled:
      return 'f';
    case TerrainNodeState::Uncovered:
      break;
  }
  return 'u';
}

// The grid's per-node vector as ny rows of nx values.
template <class T>
ordered_json rows(const SurfaceTerrainGrid& grid, const std::vector<T>& values) {
  ordered_json out = ordered_json::array();
  for (int j = 0; j < grid.ny; ++j) {
    ordered_json row = ordered_json::array();
    for (int i = 0; i < grid.nx; ++i) row.push_back(values[grid.index(i, j)]);
    out.push_back(std::move(row));
  }
  return out;
}

// The height image and its encoding: value 0 uncovered, 1..65535 from the lowest to the highest covered node.
struct HeightImage {
  io_detail::Raster<std::uint16_t> image{0, 0, 0};
  double offset_m = 0.0;
  double scale_m = 1.0;
};

HeightImage heightImage(const SurfaceTerrainGrid& grid) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    if (grid.state[k] == TerrainNodeState::Uncovered) continue;
    lo = std::min(lo, grid.height_m[k]);
    hi = std::max(hi, grid.height_m[k]);
  }
  HeightImage out;
  if (!(lo <= hi)) {  // nothing covered
    out.image = io_detail::Raster<std::uint16_t>(grid.nx, grid.ny, 0);
    return out;
  }
  // A flat model still gets a positive scale (1 micrometre).
  out.scale_m = hi > lo ? (hi - lo) / 65534.0 : 1e-6;
  out.offset_m = lo - out.scale_m;
  out.image = io_detail::northUpImage<std::uint16_t>(grid, 0, [&](int i, int j) -> std::optional<std::uint16_t> {
    const std::size_t k = grid.index(i, j);
    if (grid.state[k] == TerrainNodeState::Uncovered) return std::nullopt;
    const double v = 1.0 + std::round((grid.height_m[k] - lo) / out.scale_m);
    return static_cast<std::uint16_t>(std::clamp(v, 1.0, 65535.0));
  });
  return out;
}

io_detail::Raster<io_detail::Rgb8> slopeImage(const SurfaceTerrainModel& model) {
  return io_detail::northUpImage<io_detail::Rgb8>(
      model.grid(), {0, 0, 0}, [&](int i, int j) -> std::optional<io_detail::Rgb8> {
        const double slope = model.nodeSlopeDeg(i, j);
        if (std::isnan(slope)) return std::nullopt;
        // Green -> yellow -> red.
        const double t = std::clamp(slope / kSlopeColorScaleMaxDeg, 0.0, 1.0);
        const auto channel = [](double v) {
          return static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(v, 0.0, 1.0)));
        };
        return io_detail::Rgb8{channel(2.0 * t), channel(2.0 * (1.0 - t)), 0};
      });
}

// ---------------------------------------------------------------------------------------------------------
// Reading

// format, format_version, units and conventions; `kind` gets the model kind.
Status readHeader(const JsonDocument& doc, std::string& kind) {
  const json& root = doc.root();
  TILAM_RETURN_IF_ERROR(doc.expectObject(root, ""));
  const ObjectReader top(doc, root, "");
  if (!root.contains("format"))
    return Error(doc.at("") + "missing key 'format' (expected \"" + kFormatName + "\"): not a TILAM terrain model");
  TILAM_RETURN_IF_ERROR(top.exactString("format", kFormatName));
  std::int64_t version = 0;
  TILAM_RETURN_IF_ERROR(top.integer("format_version", 0, 1000000, version));
  if (version != kFormatVersion)
    return Error(doc.at("format_version") + "format_version is " + std::to_string(version) + "; this build reads " +
                 kFormatName + " version " + std::to_string(kFormatVersion) + " only");
  TILAM_RETURN_IF_ERROR(top.string("kind", kind));
  if (kind != "surface" && kind != "paper")
    return Error(doc.at("kind") + "kind: expected \"surface\" or \"paper\", found " +
                 JsonDocument::describe(json(kind)));
  auto units = top.object("units");
  if (!units) return units.error();
  TILAM_RETURN_IF_ERROR(units->onlyKeys({"length", "angle"}));
  TILAM_RETURN_IF_ERROR(units->exactString("length", "m"));
  TILAM_RETURN_IF_ERROR(units->exactString("angle", "rad"));
  auto conventions = top.object("conventions");
  if (!conventions) return conventions.error();
  TILAM_RETURN_IF_ERROR(conventions->onlyKeys({"euler", "pitch", "grid"}));
  TILAM_RETURN_IF_ERROR(conventions->exactString("euler", kEulerConvention));
  TILAM_RETURN_IF_ERROR(conventions->exactString("pitch", kPitchConvention));
  return Status::ok();
}

Status readRobot(const ObjectReader& top, RobotGeometry& robot) {
  auto r = top.object("robot");
  if (!r) return r.error();
  TILAM_RETURN_IF_ERROR(r->onlyKeys({"footprint_length_m", "footprint_width_m"}));
  TILAM_RETURN_IF_ERROR(r->number("footprint_length_m", robot.footprint_length_m));
  TILAM_RETURN_IF_ERROR(r->number("footprint_width_m", robot.footprint_width_m));
  return Status::ok();
}

Status readSettings(const ObjectReader& top, SurfaceTerrainSettings& s) {
  auto o = top.object("settings");
  if (!o) return o.error();
  TILAM_RETURN_IF_ERROR(
      o->onlyKeys({"cell_size_m", "fit_radius_m", "fit_degree", "min_points_per_fit", "min_fit_spread_fraction",
                   "robust_iterations", "robust_scale_floor_m", "max_fill_distance_m", "fill_slope_sigma_rad",
                   "base_height_above_ground_m", "max_grid_nodes"}));
  TILAM_RETURN_IF_ERROR(o->number("cell_size_m", s.cell_size_m));
  TILAM_RETURN_IF_ERROR(o->number("fit_radius_m", s.fit_radius_m));
  TILAM_RETURN_IF_ERROR(o->integer("fit_degree", s.fit_degree));
  TILAM_RETURN_IF_ERROR(o->integer("min_points_per_fit", s.min_points_per_fit));
  TILAM_RETURN_IF_ERROR(o->number("min_fit_spread_fraction", s.min_fit_spread_fraction));
  TILAM_RETURN_IF_ERROR(o->integer("robust_iterations", s.robust_iterations));
  TILAM_RETURN_IF_ERROR(o->number("robust_scale_floor_m", s.robust_scale_floor_m));
  TILAM_RETURN_IF_ERROR(o->number("max_fill_distance_m", s.max_fill_distance_m));
  TILAM_RETURN_IF_ERROR(o->number("fill_slope_sigma_rad", s.fill_slope_sigma_rad));
  TILAM_RETURN_IF_ERROR(o->number("base_height_above_ground_m", s.base_height_above_ground_m));
  std::uint64_t max_nodes = 0;
  TILAM_RETURN_IF_ERROR(o->unsignedInteger("max_grid_nodes", max_nodes));
  s.max_grid_nodes = static_cast<std::size_t>(max_nodes);
  if (Status v = s.validate(); !v) return Error(o->at() + v.message());
  return Status::ok();
}

Status readSettings(const ObjectReader& top, PaperTerrainSettings& s) {
  auto o = top.object("settings");
  if (!o) return o.error();
  TILAM_RETURN_IF_ERROR(o->onlyKeys({"step_m", "corner_radius_m", "min_points_per_corner", "min_fit_spread_fraction",
                                     "robust_iterations", "robust_scale_floor_m", "min_triangles",
                                     "min_regressor_std_m", "max_distance_from_path_m", "base_height_above_ground_m"}));
  TILAM_RETURN_IF_ERROR(o->number("step_m", s.step_m));
  TILAM_RETURN_IF_ERROR(o->number("corner_radius_m", s.corner_radius_m));
  TILAM_RETURN_IF_ERROR(o->integer("min_points_per_corner", s.min_points_per_corner));
  TILAM_RETURN_IF_ERROR(o->number("min_fit_spread_fraction", s.min_fit_spread_fraction));
  TILAM_RETURN_IF_ERROR(o->integer("robust_iterations", s.robust_iterations));
  TILAM_RETURN_IF_ERROR(o->number("robust_scale_floor_m", s.robust_scale_floor_m));
  TILAM_RETURN_IF_ERROR(o->integer("min_triangles", s.min_triangles));
  TILAM_RETURN_IF_ERROR(o->number("min_regressor_std_m", s.min_regressor_std_m));
  TILAM_RETURN_IF_ERROR(o->number("max_distance_from_path_m", s.max_distance_from_path_m));
  TILAM_RETURN_IF_ERROR(o->number("base_height_above_ground_m", s.base_height_above_ground_m));
  if (Status v = s.validate(); !v) return Error(o->at() + v.message());
  return Status::ok();
}

// ny rows of nx values, each converted by `read(value, path, out)`.
template <class T, class Read>
Status readRows(const JsonDocument& doc, const json& value, const std::string& path, const SurfaceTerrainGrid& grid,
                std::vector<T>& out, Read read) {
  TILAM_RETURN_IF_ERROR(doc.expectArray(value, path, static_cast<std::size_t>(grid.ny)));
  out.assign(grid.size(), T{});
  for (int j = 0; j < grid.ny; ++j) {
    const std::string row_path = JsonDocument::element(path, static_cast<std::size_t>(j));
    const json& row = value[static_cast<std::size_t>(j)];
    TILAM_RETURN_IF_ERROR(doc.expectArray(row, row_path, static_cast<std::size_t>(grid.nx)));
    for (int i = 0; i < grid.nx; ++i)
      TILAM_RETURN_IF_ERROR(read(row[static_cast<std::size_t>(i)],
                                 JsonDocument::element(row_path, static_cast<std::size_t>(i)), out[grid.index(i, j)]));
  }
  return Status::ok();
}

Result<SurfaceTerrainModel> readSurface(const JsonDocument& doc) {
  const ObjectReader top(doc, doc.root(), "");
  TILAM_RETURN_IF_ERROR(top.onlyKeys(
      {"format", "format_version", "kind", "units", "conventions", "robot", "settings", "grid", "nodes", "images"}));
  RobotGeometry robot;
  TILAM_RETURN_IF_ERROR(readRobot(top, robot));
  SurfaceTerrainSettings settings;
  TILAM_RETURN_IF_ERROR(readSettings(top, settings));

  SurfaceTerrainGrid grid;
  auto g = top.object("grid");
  if (!g) return g.error();
  TILAM_RETURN_IF_ERROR(g->onlyKeys({"origin_W", "cell_size_m", "nx", "ny"}));
  TILAM_RETURN_IF_ERROR(g->numbers("origin_W", 2, grid.origin_W.data()));
  TILAM_RETURN_IF_ERROR(g->number("cell_size_m", grid.cell_size_m));
  std::int64_t nx = 0, ny = 0;
  TILAM_RETURN_IF_ERROR(g->integer("nx", 2, kMaxGridSide, nx));
  TILAM_RETURN_IF_ERROR(g->integer("ny", 2, kMaxGridSide, ny));
  if (static_cast<double>(nx) * static_cast<double>(ny) > static_cast<double>(settings.max_grid_nodes))
    return Error(doc.at("grid") + "grid: " + std::to_string(nx) + " x " + std::to_string(ny) +
                 " nodes exceed settings.max_grid_nodes = " + std::to_string(settings.max_grid_nodes));
  grid.nx = static_cast<int>(nx);
  grid.ny = static_cast<int>(ny);

  auto nodes = top.object("nodes");
  if (!nodes) return nodes.error();
  TILAM_RETURN_IF_ERROR(
      nodes->onlyKeys({"state", "height_m", "fit_rms_m", "point_count", "height_sigma_m", "slope_sigma_rad"}));
  const auto number = [&doc](const json& v, const std::string& path, double& out) { return doc.number(v, path, out); };
  const auto readNumbers = [&](const char* key, std::vector<double>& out) -> Status {
    auto v = nodes->member(key);
    if (!v) return v.error();
    return readRows(doc, **v, nodes->childPath(key), grid, out, number);
  };
  TILAM_RETURN_IF_ERROR(readNumbers("height_m", grid.height_m));
  TILAM_RETURN_IF_ERROR(readNumbers("fit_rms_m", grid.fit_rms_m));
  TILAM_RETURN_IF_ERROR(readNumbers("height_sigma_m", grid.height_sigma_m));
  TILAM_RETURN_IF_ERROR(readNumbers("slope_sigma_rad", grid.slope_sigma_rad));
  auto counts = nodes->member("point_count");
  if (!counts) return counts.error();
  TILAM_RETURN_IF_ERROR(readRows(doc, **counts, nodes->childPath("point_count"), grid, grid.point_count,
                                 [&doc](const json& v, const std::string& path, std::uint32_t& out) -> Status {
                                   std::int64_t n = 0;
                                   TILAM_RETURN_IF_ERROR(
                                       doc.integer(v, path, 0, std::numeric_limits<std::uint32_t>::max(), n));
                                   out = static_cast<std::uint32_t>(n);
                                   return Status::ok();
                                 }));
  auto states = nodes->member("state");
  if (!states) return states.error();
  const std::string states_path = nodes->childPath("state");
  TILAM_RETURN_IF_ERROR(doc.expectArray(**states, states_path, static_cast<std::size_t>(grid.ny)));
  grid.state.assign(grid.size(), TerrainNodeState::Uncovered);
  for (int j = 0; j < grid.ny; ++j) {
    const std::string row_path = JsonDocument::element(states_path, static_cast<std::size_t>(j));
    std::string row;
    TILAM_RETURN_IF_ERROR(doc.string((**states)[static_cast<std::size_t>(j)], row_path, row));
    if (row.size() != static_cast<std::size_t>(grid.nx))
      return Error(doc.at(row_path) + row_path + ": expected " + std::to_string(grid.nx) + " characters, found " +
                   std::to_string(row.size()));
    for (int i = 0; i < grid.nx; ++i) {
      const char c = row[static_cast<std::size_t>(i)];
      TerrainNodeState& state = grid.state[grid.index(i, j)];
      if (c == 'm') {
        state = TerrainNodeState::Measured;
      } else if (c == 'f') {
        state = TerrainNodeState::Filled;
      } else if (c != 'u') {
        return Error(doc.at(row_path) + row_path + ": character " + std::to_string(i) + " is '" + std::string(1, c) +
                     "', expected 'm', 'f' or 'u'");
      }
    }
  }

  // The images' description is checked (strict reader) but the images themselves are not needed.
  auto images = top.object("images");
  if (!images) return images.error();
  TILAM_RETURN_IF_ERROR(images->onlyKeys({"height", "slope"}));
  auto height = images->object("height");
  if (!height) return height.error();
  TILAM_RETURN_IF_ERROR(height->onlyKeys({"file", "encoding", "offset_m", "scale_m"}));
  std::string text;
  double value = 0.0;
  TILAM_RETURN_IF_ERROR(height->string("file", text));
  TILAM_RETURN_IF_ERROR(height->string("encoding", text));
  TILAM_RETURN_IF_ERROR(height->number("offset_m", value));
  TILAM_RETURN_IF_ERROR(height->number("scale_m", value));
  auto slope = images->object("slope");
  if (!slope) return slope.error();
  TILAM_RETURN_IF_ERROR(slope->onlyKeys({"file", "encoding", "max_slope_deg"}));
  TILAM_RETURN_IF_ERROR(slope->string("file", text));
  TILAM_RETURN_IF_ERROR(slope->string("encoding", text));
  TILAM_RETURN_IF_ERROR(slope->number("max_slope_deg", value));

  auto model = SurfaceTerrainModel::fromGrid(std::move(grid), robot, settings);
  if (!model) return model.error().withContext(doc.source());
  return model;
}

Status readFit(const ObjectReader& fits, const char* key, const char* value, const char* regressor,
               PaperLinearFit& fit) {
  auto o = fits.object(key);
  if (!o) return o.error();
  TILAM_RETURN_IF_ERROR(o->onlyKeys(
      {"value", "regressor", "slope", "intercept", "sigma", "count", "regressor_min", "regressor_max", "constant"}));
  TILAM_RETURN_IF_ERROR(o->exactString("value", value));
  TILAM_RETURN_IF_ERROR(o->exactString("regressor", regressor));
  TILAM_RETURN_IF_ERROR(o->number("slope", fit.slope));
  TILAM_RETURN_IF_ERROR(o->number("intercept", fit.intercept));
  TILAM_RETURN_IF_ERROR(o->number("sigma", fit.sigma));
  std::uint64_t count = 0;
  TILAM_RETURN_IF_ERROR(o->unsignedInteger("count", count));
  fit.count = static_cast<std::size_t>(count);
  TILAM_RETURN_IF_ERROR(o->number("regressor_min", fit.regressor_min));
  TILAM_RETURN_IF_ERROR(o->number("regressor_max", fit.regressor_max));
  TILAM_RETURN_IF_ERROR(o->boolean("constant", fit.constant));
  return Status::ok();
}

Result<PaperTerrainModel> readPaper(const JsonDocument& doc) {
  const ObjectReader top(doc, doc.root(), "");
  TILAM_RETURN_IF_ERROR(top.onlyKeys(
      {"format", "format_version", "kind", "units", "conventions", "robot", "settings", "fits", "triangles"}));
  RobotGeometry robot;
  TILAM_RETURN_IF_ERROR(readRobot(top, robot));
  PaperTerrainSettings settings;
  TILAM_RETURN_IF_ERROR(readSettings(top, settings));
  auto fits = top.object("fits");
  if (!fits) return fits.error();
  TILAM_RETURN_IF_ERROR(fits->onlyKeys({"h1", "h2", "h3"}));
  PaperLinearFit h1, h2, h3;
  TILAM_RETURN_IF_ERROR(readFit(*fits, "h1", "theta_rad", "x_m", h1));
  TILAM_RETURN_IF_ERROR(readFit(*fits, "h2", "alpha_rad", "y_m", h2));
  TILAM_RETURN_IF_ERROR(readFit(*fits, "h3", "phi_rad", "z_m", h3));

  auto list = top.member("triangles");
  if (!list) return list.error();
  TILAM_RETURN_IF_ERROR(doc.expectArray(**list, "triangles"));
  std::vector<PaperTriangle> triangles;
  triangles.reserve((*list)->size());
  for (std::size_t k = 0; k < (*list)->size(); ++k) {
    const std::string path = JsonDocument::element("triangles", k);
    const json& value = (**list)[k];
    TILAM_RETURN_IF_ERROR(doc.expectObject(value, path));
    const ObjectReader t(doc, value, path);
    TILAM_RETURN_IF_ERROR(t.onlyKeys({"A_W", "B_W", "C_W", "path_s_m", "theta_rad", "alpha_rad", "phi_rad"}));
    PaperTriangle tri;
    TILAM_RETURN_IF_ERROR(t.numbers("A_W", 3, tri.A_W.data()));
    TILAM_RETURN_IF_ERROR(t.numbers("B_W", 3, tri.B_W.data()));
    TILAM_RETURN_IF_ERROR(t.numbers("C_W", 3, tri.C_W.data()));
    TILAM_RETURN_IF_ERROR(t.number("path_s_m", tri.path_s_m));
    TILAM_RETURN_IF_ERROR(t.number("theta_rad", tri.theta_rad));
    TILAM_RETURN_IF_ERROR(t.number("alpha_rad", tri.alpha_rad));
    TILAM_RETURN_IF_ERROR(t.number("phi_rad", tri.phi_rad));
    triangles.push_back(tri);
  }
  auto model = PaperTerrainModel::fromParts(std::move(triangles), h1, h2, h3, robot, settings);
  if (!model) return model.error().withContext(doc.source());
  return model;
}

// Parses the JSON text and reads its header; `kind` gets the model kind.
Result<JsonDocument> parseTerrainText(std::string_view json_text, std::string_view source, std::string& kind) {
  auto doc = JsonDocument::parse(json_text, source);
  if (!doc) return doc.error();
  TILAM_RETURN_IF_ERROR(readHeader(*doc, kind));
  return doc;
}

// Reads and parses the file and reads its header; `kind` gets the model kind.
Result<JsonDocument> parseTerrainFile(const std::filesystem::path& json_path, std::string& kind) {
  auto text = readWholeFile(json_path);
  if (!text) return text.error();
  return parseTerrainText(*text, json_path.string(), kind);
}

// Either kind, by the document's "kind".
Result<std::shared_ptr<const TerrainModel>> readAnyModel(const JsonDocument& doc, const std::string& kind) {
  if (kind == "surface") {
    auto model = readSurface(doc);
    if (!model) return model.error();
    return std::shared_ptr<const TerrainModel>(std::make_shared<const SurfaceTerrainModel>(std::move(model).value()));
  }
  auto model = readPaper(doc);
  if (!model) return model.error();
  return std::shared_ptr<const TerrainModel>(std::make_shared<const PaperTerrainModel>(std::move(model).value()));
}

Status expectKind(const JsonDocument& doc, const std::string& kind, const char* expected) {
  if (kind != expected)
    return Error(doc.at("kind") + "kind is \"" + kind + "\", expected a " + expected + " terrain model");
  return Status::ok();
}

}  // namespace

TerrainImagePaths terrainImagePaths(const std::filesystem::path& json_path) {
  const std::filesystem::path dir = json_path.parent_path();
  const std::string stem = json_path.stem().string();
  return TerrainImagePaths{dir / (stem + ".png"), dir / (stem + "-slope.png")};
}

Status writeTerrainModel(const std::filesystem::path& json_path, const SurfaceTerrainModel& model) {
  const SurfaceTerrainGrid& grid = model.grid();
  const TerrainImagePaths images = terrainImagePaths(json_path);
  const HeightImage height = heightImage(grid);
  auto height_png = io_detail::encodePng(height.image, images.height_png);
  if (!height_png) return height_png.error();
  auto slope_png = io_detail::encodePng(slopeImage(model), images.slope_png);
  if (!slope_png) return slope_png.error();

  ordered_json j = header("surface", model.robot());
  j["conventions"]["grid"] = kGridConvention;
  j["settings"] = toJson(model.settings());
  j["grid"] = ordered_json{{"origin_W", ordered_json::array({grid.origin_W.x(), grid.origin_W.y()})},
                           {"cell_size_m", grid.cell_size_m},
                           {"nx", grid.nx},
                           {"ny", grid.ny}};
  ordered_json states = ordered_json::array();
  for (int r = 0; r < grid.ny; ++r) {
    std::string row(static_cast<std::size_t>(grid.nx), 'u');
    for (int i = 0; i < grid.nx; ++i) row[static_cast<std::size_t>(i)] = stateChar(grid.state[grid.index(i, r)]);
    states.push_back(row);
  }
  j["nodes"] = ordered_json{{"state", states},
                            {"height_m", rows(grid, grid.height_m)},
                            {"fit_rms_m", rows(grid, grid.fit_rms_m)},
                            {"point_count", rows(grid, grid.point_count)},
                            {"height_sigma_m", rows(grid, grid.height_sigma_m)},
                            {"slope_sigma_rad", rows(grid, grid.slope_sigma_rad)}};
  j["images"] = ordered_json{{"height",
                              {{"file", images.height_png.filename().string()},
                               {"encoding", kHeightEncoding},
                               {"offset_m", height.offset_m},
                               {"scale_m", height.scale_m}}},
                             {"slope",
                              {{"file", images.slope_png.filename().string()},
                               {"encoding", kSlopeEncoding},
                               {"max_slope_deg", kSlopeColorScaleMaxDeg}}}};
  // Images first, the JSON last: the JSON on disk always describes a complete model.
  TILAM_RETURN_IF_ERROR(writeFileAtomically(images.height_png, *height_png));
  TILAM_RETURN_IF_ERROR(writeFileAtomically(images.slope_png, *slope_png));
  return writeFileAtomically(json_path, formatJson(j, kTerrainLayout));
}

Status writeTerrainModel(const std::filesystem::path& json_path, const PaperTerrainModel& model) {
  ordered_json j = header("paper", model.robot());
  j["settings"] = toJson(model.settings());
  j["fits"] = ordered_json{{"h1", toJson(model.h1(), "theta_rad", "x_m")},
                           {"h2", toJson(model.h2(), "alpha_rad", "y_m")},
                           {"h3", toJson(model.h3(), "phi_rad", "z_m")}};
  ordered_json triangles = ordered_json::array();
  for (const PaperTriangle& t : model.triangles())
    triangles.push_back(ordered_json{{"A_W", vec(t.A_W)},
                                     {"B_W", vec(t.B_W)},
                                     {"C_W", vec(t.C_W)},
                                     {"path_s_m", t.path_s_m},
                                     {"theta_rad", t.theta_rad},
                                     {"alpha_rad", t.alpha_rad},
                                     {"phi_rad", t.phi_rad}});
  j["triangles"] = triangles;
  return writeFileAtomically(json_path, formatJson(j, kTerrainLayout));
}

Result<SurfaceTerrainModel> readSurfaceTerrainModel(const std::filesystem::path& json_path) {
  std::string kind;
  auto doc = parseTerrainFile(json_path, kind);
  if (!doc) return doc.error();
  TILAM_RETURN_IF_ERROR(expectKind(*doc, kind, "surface"));
  return readSurface(*doc);
}

Result<PaperTerrainModel> readPaperTerrainModel(const std::filesystem::path& json_path) {
  std::string kind;
  auto doc = parseTerrainFile(json_path, kind);
  if (!doc) return doc.error();
  TILAM_RETURN_IF_ERROR(expectKind(*doc, kind, "paper"));
  return readPaper(*doc);
}

Result<std::shared_ptr<const TerrainModel>> readTerrainModel(const std::filesystem::path& json_path) {
  std::string kind;
  auto doc = parseTerrainFile(json_path, kind);
  if (!doc) return doc.error();
  return readAnyModel(*doc, kind);
}

Result<std::shared_ptr<const TerrainModel>> parseTerrainModel(std::string_view json_text, std::string_view source) {
  std::string kind;
  auto doc = parseTerrainText(json_text, source, kind);
  if (!doc) return doc.error();
  return readAnyModel(*doc, kind);
}

std::string formatObservabilityMapJson(const ObservabilityMap& map) {
  nlohmann::json j;
  j["format"] = "tilam-observability-map";
  j["format_version"] = 1;
  j["grid"] = {{"origin_W", {map.origin_W.x(), map.origin_W.y()}},
               {"cell_size_m", map.cell_size_m},
               {"nx", map.nx},
               {"ny", map.ny},
               {"headings_sampled", map.headings_sampled}};
  const auto rows = [&](const std::vector<double>& values) {
    nlohmann::json out = nlohmann::json::array();
    for (int r = 0; r < map.ny; ++r) {
      nlohmann::json row = nlohmann::json::array();
      for (int i = 0; i < map.nx; ++i) {
        const std::size_t k =
            static_cast<std::size_t>(r) * static_cast<std::size_t>(map.nx) + static_cast<std::size_t>(i);
        const double v = k < values.size() ? values[k] : std::numeric_limits<double>::quiet_NaN();
        row.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr));  // NaN: not covered
      }
      out.push_back(std::move(row));
    }
    return out;
  };
  j["heading_rad"] = rows(map.heading_rad);
  j["along_information"] = rows(map.along_information);
  j["across_information"] = rows(map.across_information);
  j["min_eigenvalue"] = rows(map.min_eigenvalue);
  j["worst_along_information"] = rows(map.worst_along_information);
  j["best_along_information"] = rows(map.best_along_information);
  return j.dump(1) + "\n";
}

Status writeObservabilityMap(const std::filesystem::path& json_path, const ObservabilityMap& map) {
  return writeFileAtomically(json_path, formatObservabilityMapJson(map));
}

}  // namespace tilam

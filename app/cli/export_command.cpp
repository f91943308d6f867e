// tilam export: the results of `tilam process` in the formats of other tools (batch parity with the GUI's
// export menu). Reads SESSION/results/<method>/ (results_store.h) and writes only what is asked for.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/terrain_export.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/trajectory_export.h"
#include "tilam/io/tum.h"

namespace tilam::cli {
namespace {

namespace fs = std::filesystem;

struct ExportOptions {
  std::string session;
  std::string method = "tilam";
  std::string map, trajectory, trajectory_format, terrain, report;
  bool force = false;
};

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// A terrain model of the results and where it goes in --terrain OUT_DIR.
struct TerrainExport {
  std::shared_ptr<const TerrainModel> model;
  fs::path json;
  std::optional<fs::path> tiff;  // surface models

  // Every file the export writes.
  std::vector<fs::path> files() const {
    std::vector<fs::path> out = {json};
    if (tiff) {
      const TerrainImagePaths images = terrainImagePaths(json);
      out.insert(out.end(), {images.height_png, images.slope_png, *tiff, terrainWorldFilePath(*tiff)});
    }
    return out;
  }
};

// The terrain models of the results, read, with their output files in `out_dir`.
Result<std::vector<TerrainExport>> readTerrainModels(const fs::path& results, const fs::path& out_dir) {
  const fs::path dir = results / "terrain";
  std::error_code ec;
  std::vector<fs::path> files;
  if (fs::is_directory(dir, ec)) {
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
  }
  if (ec) return Error(dir.string() + ": cannot list the terrain models: " + ec.message());
  if (files.empty()) return Error(dir.string() + ": no terrain models in these results");
  std::sort(files.begin(), files.end());
  std::vector<TerrainExport> models;
  for (const fs::path& file : files) {
    auto model = readTerrainModel(file);
    if (!model) return model.error();
    TerrainExport t;
    t.model = *model;
    t.json = out_dir / file.filename();
    if (dynamic_cast<const SurfaceTerrainModel*>(t.model.get()) != nullptr)
      t.tiff = out_dir / (file.stem().string() + ".tif");
    models.push_back(std::move(t));
  }
  return models;
}

// Where the results are, or an error that says how to make them.
Result<fs::path> resultsDirectory(const ExportOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(o.session, ec)) return Error(o.session + ": not a directory (expected a session directory)");
  const fs::path dir = runResultsDirectory(o.session, o.method);
  if (fs::is_directory(dir, ec)) return dir;
  const bool base_method = o.method == "tilam" || o.method == "icp-slam" || o.method == "odometry";
  std::string message =
      dir.string() + ": no results; run 'tilam process " + o.session +
      (base_method ? " --method " + o.method + "' first" : "' with the options of the run '" + o.method + "' first");
  std::vector<std::string> present;
  if (fs::is_directory(dir.parent_path(), ec)) {
    for (const auto& entry : fs::directory_iterator(dir.parent_path(), ec))
      if (entry.is_directory() && entry.path().filename().string().find(".tmp-") == std::string::npos)
        present.push_back(entry.path().filename().string());
  }
  std::sort(present.begin(), present.end());
  if (!present.empty()) {
    message += " (results there: ";
    for (std::size_t i = 0; i < present.size(); ++i) message += (i ? ", " : "") + present[i];
    message += ")";
  }
  return Error(message);
}

int runExport(const ExportOptions& o) {
  Result<fs::path> results = resultsDirectory(o);
  if (!results) return fail(results.message());

  // Read everything first: a bad input writes nothing.
  std::optional<PointCloud> map;
  if (!o.map.empty()) {
    Result<LoadedCloud> loaded = readPointCloud(*results / "map.pcd");  // `ground` reads back as the labels
    if (!loaded) return fail(loaded.message());
    map = std::move(loaded->cloud);
  }
  std::optional<Trajectory> trajectory;
  if (!o.trajectory.empty()) {
    Result<Trajectory> read = readTum(*results / "trajectory.tum");
    if (!read) return fail(read.message());
    trajectory = std::move(read).value();
  }
  std::optional<std::string> report;
  if (!o.report.empty()) {
    Result<std::string> read =
        readWholeFile(*results / (lowerExtension(o.report) == ".json" ? "report.json" : "report.md"));
    if (!read) return fail(read.message());
    report = std::move(read).value();
  }
  std::vector<TerrainExport> terrain;
  if (!o.terrain.empty()) {
    Result<std::vector<TerrainExport>> read = readTerrainModels(*results, o.terrain);
    if (!read) return fail(read.message());
    terrain = std::move(read).value();
  }

  // Then refuse to replace anything without --force, before the first write.
  std::vector<fs::path> outputs;
  for (const std::string* path : {&o.map, &o.trajectory, &o.report})
    if (!path->empty()) outputs.emplace_back(*path);
  for (const TerrainExport& t : terrain) {
    const std::vector<fs::path> files = t.files();
    outputs.insert(outputs.end(), files.begin(), files.end());
  }
  std::error_code ec;
  if (!o.terrain.empty() && fs::exists(o.terrain, ec) && !fs::is_directory(o.terrain, ec))
    return fail(o.terrain + ": exists and is not a directory");
  if (!o.force) {
    for (const fs::path& path : outputs)
      if (fs::exists(fs::symlink_status(path, ec))) return fail(path.string() + ": exists (use --force to replace it)");
  }

  if (map) {
    CloudWriteOptions options;
    options.label_field = LabelField::Ground;  // PCD keeps the pipeline's classification as `ground`
    if (Status s = writePointCloud(o.map, *map, options); !s) return fail(s.message());
    std::cout << "map: " << map->size() << " points -> " << o.map << "\n";
  }
  if (trajectory) {
    const TrajectoryFormat format = o.trajectory_format.empty() ? *trajectoryFormatFromPath(o.trajectory)
                                                                : *trajectoryFormatFromString(o.trajectory_format);
    if (Status s = writeTrajectory(o.trajectory, *trajectory, format); !s) return fail(s.message());
    std::cout << "trajectory: " << trajectory->size() << " poses (" << toString(format) << ") -> " << o.trajectory
              << "\n";
  }
  if (!terrain.empty()) {
    fs::create_directories(o.terrain, ec);
    if (ec) return fail(o.terrain + ": cannot create the directory: " + ec.message());
    for (const TerrainExport& t : terrain) {
      if (const auto* surface = dynamic_cast<const SurfaceTerrainModel*>(t.model.get())) {
        if (Status s = writeTerrainModel(t.json, *surface); !s) return fail(s.message());
        if (Status s = writeTerrainHeightTiff(*t.tiff, *surface); !s) return fail(s.message());
      } else if (const auto* paper = dynamic_cast<const PaperTerrainModel*>(t.model.get())) {
        if (Status s = writeTerrainModel(t.json, *paper); !s) return fail(s.message());
      }
    }
    std::cout << "terrain: " << terrain.size() << " models -> " << o.terrain << "\n";
  }
  if (report) {
    if (Status s = writeFileAtomically(o.report, *report); !s) return fail(s.message());
    std::cout << "report -> " << o.report << "\n";
  }
  return kExitOk;
}

// CLI11 validators: an empty string accepts the value.
std::string checkMapPath(const std::string& path) {
  const std::optional<CloudFormat> f = cloudFormatFromPath(path);
  if (f == CloudFormat::Pcd || f == CloudFormat::Ply || f == CloudFormat::Csv) return {};
  return "expected a .pcd, .ply, .xyz, .txt or .csv file, got '" + path + "'";
}

std::string checkReportPath(const std::string& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".md" || ext == ".json" ? std::string() : "expected a .md or .json file, got '" + path + "'";
}

std::string checkMethod(const std::string& method) {
  if (method.empty() || method == "." || method == ".." || method.find('/') != std::string::npos)
    return "expected the name of a results directory (tilam, icp-slam, odometry, tilam-no-terrain-update, ...), "
           "got '" +
           method + "'";
  return {};
}

}  // namespace

void addExportCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Export the results of 'tilam process' (SESSION/results/<method>/) in the formats of other tools. Give at\n"
      "least one output; existing files are kept unless --force is given (nothing is written then).\n"
      "  --map         the global map (x y z intensity; PCD also keeps the scan index `line` and the pipeline's\n"
      "                ground split `ground`): .pcd, .ply (binary), .xyz/.txt (space-separated), .csv\n"
      "  --trajectory  T_W_B at every IMU sample: .tum (timestamp tx ty tz qx qy qz qw), .kitti (KITTI odometry:\n"
      "                12 numbers of the 3x4 matrix [R|t] per line, no times), .csv (t_s,x_m,y_m,z_m,roll_deg,\n"
      "                pitch_deg,yaw_deg; R = Rz(yaw) Ry(pitch) Rx(roll), positive pitch nose down)\n"
      "  --terrain     each terrain model as NNN.json (+ NNN.png, NNN-slope.png, as in the results) and, for the\n"
      "                surface model, NNN.tif: the node heights as 32-bit float, NaN uncovered, north up, placed\n"
      "                by the world file NNN.tfw (metres in the session's world frame)\n"
      "  --report      report.md (.md) or report.json (.json)");
  cmd->add_option("SESSION", o->session, "Session directory processed by 'tilam process'")->required();
  cmd->add_option("--method", o->method,
                  "Which results: the run's directory name under SESSION/results (tilam, icp-slam, odometry, or\n"
                  "an ablation such as tilam-no-terrain-update)")
      ->check(checkMethod)
      ->capture_default_str();
  auto* map =
      cmd->add_option("--map", o->map, "Write the map here (.pcd, .ply, .xyz, .txt, .csv)")->check(checkMapPath);
  auto* trajectory = cmd->add_option("--trajectory", o->trajectory, "Write the trajectory here (.tum, .kitti, .csv)");
  cmd->add_option("--trajectory-format", o->trajectory_format,
                  "Format of --trajectory whatever its extension (tum, kitti, csv), e.g. for a KITTI 00.txt")
      ->check(CLI::IsMember({"tum", "kitti", "csv"}))
      ->needs(trajectory);
  auto* terrain = cmd->add_option("--terrain", o->terrain, "Write the terrain models into this directory");
  auto* report = cmd->add_option("--report", o->report, "Write the report here (.md or .json)")->check(checkReportPath);
  cmd->add_flag("--force", o->force, "Replace outputs that exist");
  cmd->callback([o, map, trajectory, terrain, report, &exit_code] {
    if (map->count() + trajectory->count() + terrain->count() + report->count() == 0)
      throw CLI::RequiredError("at least one of --map, --trajectory, --terrain, --report");
    if (!o->trajectory.empty() && o->trajectory_format.empty() && !trajectoryFormatFromPath(o->trajectory))
      throw CLI::ValidationError(
          "--trajectory", "expected a .tum, .kitti or .csv file (or --trajectory-format), got '" + o->trajectory + "'");
    exit_code = runExport(*o);
  });
}

}  // namespace tilam::cli

// tilam ground: separates ground from non-ground points (eq. 4-5, docs/method.md §Ground separation) and writes the
// cloud with an integer `ground` field.
#include <cctype>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/trajectory.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/csv_logs.h"
#include "tilam/io/session_store.h"

namespace tilam::cli {
namespace {

namespace fs = std::filesystem;

struct GroundOptions {
  std::string input;
  std::string session;
  std::size_t scan = 0;
  std::string out;
  std::string format;
  std::optional<double> sensor_height_m, limit_dz_m, limit_slope;
  bool force = false;
};

// What the filter runs on: the cloud as read (written back in input order), the same points in a z-up frame
// when the cloud's own frame is not (empty: it is), the sensor and the ground seed in that frame, and how the
// frame was found.
struct Input {
  std::string name;
  PointCloud cloud;
  PointCloud cloud_up;
  Eigen::Vector3d sensor = Eigen::Vector3d::Zero();
  Eigen::Vector3d seed = Eigen::Vector3d::Zero();
  std::string frame;
};

Result<Input> readCloudInput(const GroundOptions& o) {
  CloudReadOptions read_options;
  if (!o.format.empty()) {
    read_options.format = cloudFormatFromString(o.format);
    if (!read_options.format)
      return Error("--format: unknown format '" + o.format + "' (expected pcd, ply, kitti_bin, uos_3d or csv)");
  }
  Result<LoadedCloud> loaded = readPointCloud(o.input, read_options);
  if (!loaded) return loaded.error();
  Input in;
  in.name = o.input;
  in.cloud = std::move(loaded->cloud);
  double height = 0.0;
  if (o.sensor_height_m) {
    height = *o.sensor_height_m;
  } else {
    Result<double> estimated = estimateSensorHeight(in.cloud);
    if (!estimated) return estimated.error().withContext(o.input);
    height = *estimated;
  }
  std::ostringstream frame;
  frame << "sensor height " << std::fixed << std::setprecision(3) << height << " m"
        << (o.sensor_height_m ? " (given)" : " (estimated; --sensor-height to set)");
  in.frame = frame.str();
  in.seed = Eigen::Vector3d(0.0, 0.0, -height);
  return in;
}

Result<Input> readSessionInput(const GroundOptions& o) {
  const fs::path dir = o.session;
  Result<SessionManifest> manifest = readSessionManifest(dir);
  if (!manifest) return manifest.error();
  if (o.scan >= manifest->scans.size())
    return Error(o.session + ": --scan " + std::to_string(o.scan) + ", the session has " +
                 std::to_string(manifest->scans.size()) + " scans");
  if (!manifest->has_ground_truth)
    return Error(o.session + ": no " + std::string(kGroundTruthFileName) + ", so no pose to put the scan in the world");
  Result<Trajectory> truth = readGroundTruthCsv(dir / kGroundTruthFileName);
  if (!truth) return truth.error();
  const std::optional<Eigen::Isometry3d> T_W_B = interpolatePose(*truth, manifest->scans[o.scan].t_s);
  if (!T_W_B)
    return Error(o.session + ": the ground truth does not cover scan " + std::to_string(o.scan) +
                 " (t = " + std::to_string(manifest->scans[o.scan].t_s) + " s)");
  Result<Scan> scan = readSessionScan(dir, *manifest, o.scan);
  if (!scan) return scan.error();
  const Eigen::Isometry3d T_W_L = *T_W_B * manifest->robot.T_B_L;
  Input in;
  in.name = (dir / sessionScanFileName(o.scan)).string();
  in.cloud = std::move(scan->cloud_L);
  in.cloud_up = transformed(in.cloud, T_W_L);
  in.sensor = T_W_L.translation();
  in.seed = T_W_B->translation();
  in.frame = "at its ground-truth pose";
  return in;
}

int runGround(const GroundOptions& o) {
  GroundFilterSettings settings;
  if (o.limit_dz_m) settings.limit_dz_m = *o.limit_dz_m;
  if (o.limit_slope) settings.limit_slope = *o.limit_slope;
  if (Status s = settings.validate(); !s) return fail(s.message());
  if (!o.force && fs::exists(o.out)) return fail(o.out + ": exists (use --force to replace it)");

  Result<Input> input = o.session.empty() ? readCloudInput(o) : readSessionInput(o);
  if (!input) return fail(input.message());
  Input& in = *input;

  const auto start = std::chrono::steady_clock::now();
  const PointCloud& cloud_up = in.cloud_up.empty() ? in.cloud : in.cloud_up;
  Result<std::vector<PointLabel>> labels = classifyGround(cloud_up, in.sensor, in.seed, settings);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!labels) return fail(in.name + ": " + labels.message());

  std::optional<GroundScore> score;
  if (in.cloud.hasLabel()) {
    const GroundScore s = scoreGround(*labels, in.cloud.label);
    if (s.scored > 0) score = s;
  }
  PointCloud out = std::move(in.cloud);
  out.label = *labels;
  CloudWriteOptions write_options;
  write_options.label_field = LabelField::Ground;
  if (Status s = writePointCloud(o.out, out, write_options); !s) return fail(s.message());

  std::size_t ground = 0;
  for (const PointLabel l : out.label) ground += l == PointLabel::Ground;
  std::cout << in.name << ": " << out.size() << " points, " << ground << " ground, " << out.size() - ground
            << " non-ground, " << in.frame << ", " << std::fixed << std::setprecision(1) << seconds * 1e3
            << " ms; wrote " << o.out << "\n";
  if (score) {
    std::cout << "against the labels in the input: precision " << std::setprecision(4) << score->precision
              << ", recall " << score->recall << ", F1 " << score->f1 << " (" << score->scored << " points scored)\n";
  }
  return kExitOk;
}

}  // namespace

void addGroundCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<GroundOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ground",
      "Separate ground from non-ground points along scan lines (the paper's eq. 4-5; pseudo scan lines around\n"
      "the sensor for clouds without lines) and write INPUT's points, in input order, to OUT.pcd with an integer\n"
      "field `ground` (1 ground, 0 non-ground). INPUT: PCD, PLY, KITTI .bin, 3DTK .3d, CSV/XYZ, in a z-up frame\n"
      "with the sensor at the origin (a KITTI scan). A session scan's points are in the laser frame, tilted with\n"
      "the robot: give --session DIR --scan N instead to classify it at its ground-truth pose.\n"
      "When the input has labels (a session scan's true_ground), precision and recall are printed too.");
  auto* input = cmd->add_option("INPUT", o->input, "Point cloud file");
  auto* session = cmd->add_option("--session", o->session, "Session directory (instead of INPUT)")->excludes(input);
  cmd->add_option("--scan", o->scan, "Scan index in --session")->needs(session)->capture_default_str();
  cmd->add_option("--out", o->out, "Output PCD file")->required()->check([](const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".pcd" ? std::string() : "the ground field needs a .pcd output, got '" + path + "'";
  });
  cmd->add_option("--sensor-height", o->sensor_height_m,
                  "Height of the sensor above the ground under it, metres (KITTI: 1.73; default: estimated)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--limit-dz", o->limit_dz_m, "Eq. 4 height step limit, metres (default: the filter's)");
  cmd->add_option("--limit-slope", o->limit_slope, "Eq. 5 rise-over-run limit (default: the filter's)");
  cmd->add_option("--format", o->format, "Read INPUT as this format: pcd, ply, kitti_bin, uos_3d, csv")->needs(input);
  cmd->add_flag("--force", o->force, "Replace OUT if it exists");
  cmd->callback([o, input, session, &exit_code] {
    if (input->count() == 0 && session->count() == 0) throw CLI::RequiredError("INPUT or --session");
    exit_code = runGround(*o);
  });
}

}  // namespace tilam::cli

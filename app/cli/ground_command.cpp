// tilam ground: separates ground from non-ground points (eq. 4-5, docs/method.md §Ground separation) and writes the
// cloud with an integer `ground` field.
#include <cctype>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/ground/ground_split.h"
#include "tilam/core/ground/map_ground.h"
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
  std::string method = "auto";
  bool force = false;
};

// What the filter runs on: the cloud as read (written back in input order); for a session scan the same points
// in the world frame at the scan's true pose, with the sensor and the ground seed there.
struct Input {
  std::string name;
  PointCloud cloud;
  PointCloud cloud_W;
  Eigen::Vector3d sensor_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d seed_W = Eigen::Vector3d::Zero();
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
  in.cloud_W = transformed(in.cloud, T_W_L);
  in.sensor_W = T_W_L.translation();
  in.seed_W = T_W_B->translation();
  return in;
}

// The labels and one line on how they were made. A cloud file: splitGround (the method given or detected). A
// session scan is one scan at a known pose: the scan method around its sensor unless --method map.
Result<std::vector<PointLabel>> split(const GroundOptions& o, const GroundSplitSettings& settings, const Input& in,
                                      std::string& how) {
  if (in.cloud_W.empty()) {
    Result<GroundSplit> s = splitGround(in.cloud, settings);
    if (!s) return s.error();
    how = describe(*s);
    if (s->method == CloudKind::Scan && s->sensor_height_estimated) how += "; --sensor-height to set";
    if (o.method == "auto") how += "; --method to choose";
    return std::move(s->labels);
  }
  if (settings.method == GroundMethod::Map) {
    how = "map method (no sensor origin), at its ground-truth pose; chosen";
    return classifyGroundInMap(in.cloud_W, settings.map);
  }
  how = "scan method, at its ground-truth pose";
  return classifyGround(in.cloud_W, in.sensor_W, in.seed_W, settings.scan);
}

int runGround(const GroundOptions& o) {
  GroundSplitSettings settings;
  const std::optional<GroundMethod> method = groundMethodFromString(o.method);
  if (!method) return fail("--method: unknown method '" + o.method + "' (expected auto, scan or map)");
  settings.method = *method;
  settings.sensor_height_m = o.sensor_height_m;
  if (o.limit_dz_m) settings.scan.limit_dz_m = settings.map.limit_dz_m = *o.limit_dz_m;
  if (o.limit_slope) settings.scan.limit_slope = settings.map.limit_slope = *o.limit_slope;
  if (Status s = settings.scan.validate(); !s) return fail(s.message());
  if (Status s = settings.map.validate(); !s) return fail(s.message());
  if (!o.force && fs::exists(o.out)) return fail(o.out + ": exists (use --force to replace it)");

  Result<Input> input = o.session.empty() ? readCloudInput(o) : readSessionInput(o);
  if (!input) return fail(input.message());
  Input& in = *input;

  const auto start = std::chrono::steady_clock::now();
  std::string how;
  Result<std::vector<PointLabel>> labels = split(o, settings, in, how);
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
            << " non-ground, " << how << ", " << std::fixed << std::setprecision(1) << seconds * 1e3 << " ms; wrote "
            << o.out << "\n";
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
      "Separate ground from non-ground points and write INPUT's points, in input order, to OUT.pcd with an\n"
      "integer field `ground` (1 ground, 0 non-ground). INPUT: PCD, PLY, KITTI .bin, 3DTK .3d, CSV/XYZ, z up.\n"
      "Two methods: `scan` walks scan lines outward from a sensor at the origin (the paper's eq. 4-5; pseudo\n"
      "scan lines for clouds without lines; a KITTI scan); `map` needs no sensor (progressive openings of a grid\n"
      "of lowest points; merged scans, surveys). `auto` picks `map` when, seen from the origin, more than 0.5 %\n"
      "of the points lie behind nearer ones (impossible in one scan). A session scan's points are in the laser\n"
      "frame, tilted with the robot: give --session DIR --scan N instead to classify it at its ground-truth\n"
      "pose. When the input has labels (a session scan's true_ground), precision and recall are printed too.");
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
  cmd->add_option("--method", o->method, "auto, scan or map (see above)")
      ->check(CLI::IsMember({"auto", "scan", "map"}))
      ->capture_default_str();
  cmd->add_option("--limit-dz", o->limit_dz_m,
                  "Eq. 4 height step limit / the map method's height band, metres (default: the filter's)");
  cmd->add_option("--limit-slope", o->limit_slope,
                  "Eq. 5 / the map method's rise-over-run limit (default: the filter's)");
  cmd->add_option("--format", o->format, "Read INPUT as this format: pcd, ply, kitti_bin, uos_3d, csv")->needs(input);
  cmd->add_flag("--force", o->force, "Replace OUT if it exists");
  cmd->callback([o, input, session, &exit_code] {
    if (input->count() == 0 && session->count() == 0) throw CLI::RequiredError("INPUT or --session");
    exit_code = runGround(*o);
  });
}

}  // namespace tilam::cli

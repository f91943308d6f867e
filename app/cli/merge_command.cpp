// tilam merge: registers SOURCE onto TARGET (any two reader formats) with the TILAM registration engine.
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/console.h"
#include "cli/registration_json.h"
#include "tilam/core/registration/registration.h"
#include "tilam/core/rotation.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/transform_file.h"

namespace tilam::cli {
namespace {

struct MergeOptions {
  std::string source, target;
  std::string method = "gicp";
  std::string search;
  std::string init_file;
  std::vector<double> init_pose;  // x y z roll pitch yaw (m, deg)
  std::optional<double> voxel_m, max_corr_m;
  std::optional<int> threads;
  std::string out, aligned;
  bool json = false;
};

Result<PointCloud> readInput(const std::string& path, const char* role) {
  Result<LoadedCloud> loaded = readPointCloud(path);
  if (!loaded) return Error(std::string(role) + " " + loaded.message());
  return std::move(loaded->cloud);
}

int runMerge(const MergeOptions& o) {
  RegistrationSettings settings;
  if (Status s = fromString(o.method, settings.metric); !s) return fail("--method: " + s.message());
  if (!o.search.empty()) {
    if (Status s = fromString(o.search, settings.search); !s) return fail("--search: " + s.message());
  }
  if (o.voxel_m) settings.voxel_size_m = *o.voxel_m;
  if (o.max_corr_m) settings.max_correspondence_m = *o.max_corr_m;
  if (o.threads) settings.num_threads = *o.threads;
  if (Status s = settings.validate(); !s) return fail(s.message());

  Eigen::Isometry3d T_init = Eigen::Isometry3d::Identity();
  if (!o.init_file.empty()) {
    Result<Eigen::Isometry3d> T = readTransformFile(o.init_file);
    if (!T) return fail("--init: " + T.message());
    T_init = *T;
  } else if (!o.init_pose.empty()) {
    const auto& p = o.init_pose;
    T_init = makeTransform({p[0], p[1], p[2]}, {p[5] * kDegToRad, p[4] * kDegToRad, p[3] * kDegToRad});
  }

  Result<PointCloud> source = readInput(o.source, "SOURCE");
  if (!source) return fail(source.message());
  Result<PointCloud> target = readInput(o.target, "TARGET");
  if (!target) return fail(target.message());

  Result<RegistrationResult> result = [&] {
    ProgressBar bar("merge");
    return registerClouds(*target, *source, T_init, settings, bar.callback());
  }();
  if (!result) return fail(o.source + " -> " + o.target + ": " + result.message());
  const RegistrationResult& r = *result;

  if (o.json) {
    nlohmann::ordered_json j{{"source", o.source}, {"target", o.target}, {"method", o.method}};
    j.update(registrationResultJson(r));
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << describeRegistration(r);
  }
  if (!r.accepted) return fail("merge rejected by the quality gate: " + r.rejection_reason);

  if (!o.out.empty()) {
    if (Status s = writeTransformFile(o.out, r.T_target_source); !s) return fail(s.message());
  }
  if (!o.aligned.empty()) {
    if (Status s = writePointCloud(o.aligned, transformed(*source, r.T_target_source)); !s) return fail(s.message());
  }
  return kExitOk;
}

}  // namespace

void addMergeCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<MergeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "merge",
      "Register SOURCE onto TARGET (ICP) and print T_target_source, the 4x4 transform that maps source points\n"
      "into the target frame, with its quality (converged, iterations, inlier ratio, RMS). Clouds: PCD, PLY,\n"
      "KITTI .bin, 3DTK .3d, CSV/XYZ. Exits 1 when the quality gate rejects the result (nothing is written).");
  cmd->add_option("SOURCE", o->source, "Cloud to move")->required();
  cmd->add_option("TARGET", o->target, "Cloud to align to")->required();
  cmd->add_option("--method", o->method, "Error metric: p2p (the paper's), p2plane, gicp")->capture_default_str();
  cmd->add_option("--search", o->search, "Neighbour search: kdtree or cached-kdtree (default: the engine's)");
  auto* init = cmd->add_option("--init", o->init_file, "Initial guess: a 4x4 transform file (T_target_source)");
  cmd->add_option("--init-pose", o->init_pose, "Initial guess as X Y Z ROLL PITCH YAW (metres, degrees; ZYX)")
      ->expected(6)
      ->excludes(init);
  cmd->add_option("--voxel", o->voxel_m, "Voxel size of the point reduction, metres (0: none)")
      ->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--max-corr", o->max_corr_m, "Largest correspondence distance, metres")
      ->check(CLI::Range(1e-6, 1000.0));
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--out", o->out, "Write T_target_source here (4x4 text)");
  cmd->add_option("--aligned", o->aligned, "Write SOURCE transformed into the target frame (.pcd .ply .xyz .csv)");
  cmd->add_flag("--json", o->json, "Print the result as JSON");
  cmd->callback([o, &exit_code] { exit_code = runMerge(*o); });
}

}  // namespace tilam::cli

#include "tilam/inspector/scenes.h"

#include <algorithm>
#include <cmath>

#include "scene_parts.h"
#include "tilam/core/format.h"
#include "tilam/core/pipeline/evaluation.h"
#include "tilam/core/rotation.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/core/terrain/terrain_mesh.h"
#include "tilam/io/terrain_store.h"

namespace tilam::inspector {
using namespace parts;

namespace {

const PipelineResult& runOf(const MethodRuns& runs, LocalizationMethod method) {
  auto it = runs.find(method);
  if (it == runs.end() || !it->second)
    throw std::invalid_argument(std::string("buildView: no run of ") + toString(method) + " (see methodsForView)");
  return *it->second;
}

}  // namespace

const char* toString(ViewKind view) {
  switch (view) {
    case ViewKind::Scan:
      return "scan";
    case ViewKind::Ground:
      return "ground";
    case ViewKind::Terrain:
      return "terrain";
    case ViewKind::Trajectory:
      return "trajectory";
    case ViewKind::Merge:
      return "merge";
    case ViewKind::Map:
      return "map";
  }
  return "?";
}

std::optional<ViewKind> viewKindFromString(const std::string& name) {
  for (ViewKind v :
       {ViewKind::Scan, ViewKind::Ground, ViewKind::Terrain, ViewKind::Trajectory, ViewKind::Merge, ViewKind::Map})
    if (name == toString(v)) return v;
  return std::nullopt;
}

Scene scanScene(const PointCloud& scan_W, int scan_index, ColorMode mode, const std::vector<PointLabel>& truth) {
  Scene scene;
  CloudLayer layer;
  layer.name = "scan";
  layer.legend = "scan " + std::to_string(scan_index);
  layer.cloud = scan_W;
  layer.color_mode = mode;
  scene.title = "Scan " + std::to_string(scan_index) + ": " + thousands(scan_W.size()) + " points";
  if (scan_W.hasLabel()) {
    scene.notes.push_back("ground split: " + thousands(countLabel(scan_W.label, PointLabel::Ground)) + " ground, " +
                          thousands(countLabel(scan_W.label, PointLabel::NonGround)) + " non-ground");
    if (truth.size() == scan_W.size()) {
      const GroundScore score = scoreGround(scan_W.label, truth);
      if (score.scored > 0)
        scene.notes.push_back("against the true classes: precision " + formatFixed(score.precision, 3) + ", recall " +
                              formatFixed(score.recall, 3));
    }
  }
  scene.clouds.push_back(std::move(layer));
  return scene;
}

Scene terrainScene(const TerrainSnapshot& snapshot, const PointCloud& ground_W, const Trajectory& path) {
  Scene scene;
  SurfaceLayer surface = surfaceOf(snapshot.surface ? terrainMesh(*snapshot.surface) : terrainMesh(*snapshot.paper));
  surface.name = "terrain";
  surface.legend = "terrain model";
  surface.value_title = "slope (deg)";
  surface.value_min = 0.0;
  surface.value_max = kSlopeColorScaleMaxDeg;  // as the exported slope image
  double max_slope = 0.0;
  for (double v : surface.values) max_slope = std::max(max_slope, v);
  scene.title = "Terrain model of scan " + std::to_string(snapshot.scan_index) + " (" +
                std::string(snapshot.surface ? "surface" : "paper") + " model)";
  if (snapshot.surface) {
    const SurfaceTerrainGrid& grid = snapshot.surface->grid();
    scene.notes.push_back(std::to_string(grid.nx) + " x " + std::to_string(grid.ny) + " nodes of " +
                          formatFixed(grid.cell_size_m, 2) + " m, steepest " + formatFixed(max_slope, 1) + " deg");
  } else {
    scene.notes.push_back(std::to_string(snapshot.paper->triangles().size()) + " triangles along the planned path, " +
                          "steepest " + formatFixed(max_slope, 1) + " deg");
  }
  scene.surfaces.push_back(std::move(surface));
  if (!ground_W.empty()) {
    CloudLayer points;
    points.name = "ground points";
    points.legend = "ground points";
    points.cloud = ground_W;
    points.color_mode = ColorMode::Fixed;
    points.color = snapshot.paper ? Rgb{130, 130, 130} : Rgb{235, 235, 235};
    points.point_size_px = 1.0f;
    scene.clouds.push_back(std::move(points));
  }
  if (snapshot.paper) {
    // The paper model's triangles lie on the path (a path line would hide them): frame them, not the scan.
    for (const PaperTriangle& t : snapshot.paper->triangles()) scene.path.push_back(t.B_W);
    scene.frame_path_only = true;
  }
  if (!path.empty() && !snapshot.paper) {
    PolylineLayer line = trajectoryLayer(LocalizationMethod::Tilam, path, "path");
    line.name = "path";
    line.color = Rgb{255, 255, 255};
    for (auto& p : line.points) p.z() += 0.05;  // above the surface it was fitted under
    scene.path = line.points;
    scene.polylines.push_back(std::move(line));
  }
  return scene;
}

Scene trajectoryScene(const Session& session, const MethodRuns& runs) {
  Scene scene;
  scene.title = "Trajectories of session " + session.manifest.name;
  scene.camera = CameraPreset::Top;
  scene.frame_path_only = true;
  for (const auto& [method, run] : runs) {
    std::string legend = methodName(method);
    if (!session.markers.empty()) {
      const MarkerErrors e = markerErrors(run->trajectory, session.markers);
      if (e.num_scored > 0) {
        legend += ": mean marker error " + formatFixed(e.d.mean_m, 3) + " m";
        scene.notes.push_back(methodName(method) + ": mean " + formatFixed(e.d.mean_m, 3) + " m, max " +
                              formatFixed(e.d.max_abs_m, 3) + " m at " + std::to_string(e.num_scored) + " markers");
      }
    }
    scene.polylines.push_back(trajectoryLayer(method, run->trajectory, legend));
  }
  if (!session.ground_truth.empty()) {
    PolylineLayer truth;
    truth.name = "ground truth";
    truth.legend = "ground truth";
    truth.points = pathPoints(session.ground_truth);
    truth.color = palette::kGroundTruth;
    truth.radius_m = 0.012;
    scene.path = truth.points;
    scene.polylines.push_back(std::move(truth));
  }
  if (!session.markers.empty()) scene.markers.push_back(markerLayer(session.markers));
  const auto context = runs.count(LocalizationMethod::Tilam) ? runs.at(LocalizationMethod::Tilam)
                                                             : (runs.empty() ? nullptr : runs.begin()->second);
  if (context && context->map_W.hasLabel()) {
    CloudLayer trees;
    trees.name = "map non-ground";
    trees.legend = "map: non-ground points";
    trees.cloud = withLabel(context->map_W, PointLabel::NonGround);
    trees.color_mode = ColorMode::Fixed;
    trees.color = Rgb{150, 75, 70};
    trees.point_size_px = 1.0f;
    scene.clouds.push_back(std::move(trees));
  }
  return scene;
}

std::vector<Scene> mergeScenes(const MergeProposal& proposal) {
  const RegistrationResult& r = proposal.registration;
  const std::string target = proposal.target_scan < 0 ? "the map" : "scan " + std::to_string(proposal.target_scan);
  const auto side = [&](const PointCloud& source_W, const std::string& title) {
    Scene scene;
    scene.title = title;
    CloudLayer t;
    t.name = "target";
    t.legend = target;
    t.cloud = withLabel(proposal.target_W, PointLabel::NonGround);
    t.color_mode = ColorMode::Fixed;
    t.color = palette::kMergeTarget;
    CloudLayer s;
    s.name = "source";
    s.legend = "scan " + std::to_string(proposal.source_scan);
    s.cloud = withLabel(source_W, PointLabel::NonGround);
    s.color_mode = ColorMode::Fixed;
    s.color = palette::kMergeSource;
    scene.clouds.push_back(std::move(t));
    scene.clouds.push_back(std::move(s));
    return scene;
  };
  Scene before =
      side(proposal.source_before_W, "Before ICP: scan " + std::to_string(proposal.source_scan) + " and " + target);
  before.notes.push_back("non-ground points, what ICP aligns");
  Scene after = side(proposal.source_after_W, "After ICP");
  after.notes.push_back(std::string(r.converged ? "converged" : "not converged") + ", " + std::to_string(r.iterations) +
                        " iterations");
  after.notes.push_back("RMS " + formatFixed(r.rms_m, 3) + " m, inliers " + formatFixed(100.0 * r.inlier_ratio, 1) +
                        " %");
  const Eigen::Isometry3d delta = proposal.T_W_B_before.inverse() * proposal.T_W_B_after;
  const double angle_deg = Eigen::AngleAxisd(delta.rotation()).angle() * kRadToDeg;
  after.notes.push_back("correction " + formatFixed(delta.translation().norm(), 3) + " m, " +
                        formatFixed(angle_deg, 2) + " deg");
  after.notes.push_back(r.accepted ? "quality gate: accepted" : "quality gate: rejected (" + r.rejection_reason + ")");
  before.show_legend = false;
  return {std::move(before), std::move(after)};
}

Scene mapScene(const PipelineResult& run, LocalizationMethod method, const std::vector<Marker>& markers,
               ColorMode mode) {
  Scene scene;
  std::size_t merged = 0;
  for (const ScanOutcome& s : run.scans) merged += s.merged;
  scene.title = "Global map of " + methodName(method) + ": " + thousands(run.map_W.size()) + " points from " +
                std::to_string(merged) + " scans";
  CloudLayer map;
  map.name = "map";
  map.legend = "map";
  map.cloud = run.map_W;
  map.color_mode = mode;
  scene.clouds.push_back(std::move(map));
  PolylineLayer line = trajectoryLayer(method, run.trajectory, methodName(method) + " trajectory");
  line.color = Rgb{255, 255, 255};
  line.dashed = false;
  scene.path = line.points;
  scene.polylines.push_back(std::move(line));
  if (!markers.empty()) scene.markers.push_back(markerLayer(markers));
  return scene;
}

Scene interactiveMapScene(const MapBuilder& builder, ColorMode mode) {
  Scene scene;
  const std::vector<int>& merged = builder.mergedScans();
  scene.title = "Interactive map: " + thousands(builder.map().size()) + " points from " +
                std::to_string(merged.size()) + " of " + std::to_string(builder.numScans()) + " scans";
  std::string list;
  for (int i : merged) list += (list.empty() ? "" : ", ") + std::to_string(i);
  scene.notes.push_back("merged: " + list + "; " + std::to_string(builder.undoDepth()) + " merges to undo");
  CloudLayer map;
  map.name = "map";
  map.legend = "map";
  map.cloud = builder.map();
  map.color_mode = mode;
  scene.clouds.push_back(std::move(map));
  PolylineLayer poses;
  poses.name = "scan poses";
  poses.legend = "merged scan poses";
  std::vector<int> order = merged;
  std::sort(order.begin(), order.end());
  for (int i : order) poses.points.push_back(builder.pose(i).translation() + Eigen::Vector3d(0, 0, 0.05));
  poses.color = Rgb{255, 255, 255};
  MarkerLayer crosses;
  crosses.name = "scan positions";
  crosses.points = poses.points;
  crosses.color = palette::kMergeSource;
  scene.path = poses.points;
  scene.polylines.push_back(std::move(poses));
  scene.markers.push_back(std::move(crosses));
  return scene;
}

std::vector<LocalizationMethod> methodsForView(const InspectorDocument& document, const ViewRequest& request) {
  if (!document.isSession()) return {};
  switch (request.view) {
    case ViewKind::Scan:
    case ViewKind::Ground:
      if (document.session->manifest.has_ground_truth) return {};
      return {request.method};
    case ViewKind::Trajectory:
      return {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry};
    case ViewKind::Terrain:
    case ViewKind::Merge:
    case ViewKind::Map:
      return {request.method};
  }
  return {};
}

const TerrainSnapshot* terrainSnapshotAt(const PipelineResult& run, int scan) {
  if (run.terrain_models.empty()) return nullptr;
  const TerrainSnapshot* snapshot = &run.terrain_models.front();
  for (const TerrainSnapshot& t : run.terrain_models)
    if (scan >= 0 && t.scan_index <= scan) snapshot = &t;
  return snapshot;
}

Result<MapBuilder> mapBuilderFromRun(std::shared_ptr<const Session> session, const PipelineResult& run,
                                     int merged_below, const PipelineSettings& settings,
                                     const ProgressCallback& progress) {
  const std::size_t n = session->scans.size();
  std::vector<Eigen::Isometry3d> T_W_B(n, Eigen::Isometry3d::Identity());
  std::vector<const ScanOutcome*> outcome(n, nullptr);
  for (const ScanOutcome& s : run.scans)
    if (s.scan_index >= 0 && static_cast<std::size_t>(s.scan_index) < n) outcome[s.scan_index] = &s;
  for (std::size_t i = 0; i < n; ++i) {
    const ScanRecord& record = session->manifest.scans[i];
    if (outcome[i] && outcome[i]->used) {
      T_W_B[i] = outcome[i]->T_W_B_prior;
    } else if (auto T = interpolatePose(run.trajectory, record.t_s + record.duration_s)) {
      T_W_B[i] = *T;
    } else if (!run.trajectory.empty()) {
      T_W_B[i] = run.trajectory.back().T_W_B;
    }
  }
  std::vector<int> merged;
  for (const ScanOutcome& s : run.scans) {
    if (!s.merged || s.scan_index >= merged_below) continue;
    T_W_B[s.scan_index] = s.T_W_B;
    merged.push_back(s.scan_index);
  }
  if (merged.empty()) return Error("no scan before scan " + std::to_string(merged_below) + " is in the map");
  MapBuilderSettings builder_settings;
  builder_settings.ground = settings.ground;
  builder_settings.registration = settings.registration;
  builder_settings.map_voxel_m = settings.map_voxel_m;
  return MapBuilder::create(std::move(session), std::move(T_W_B), std::move(merged), builder_settings, progress);
}

Result<std::vector<Scene>> buildView(const InspectorDocument& document, const MethodRuns& runs,
                                     const ViewRequest& request, const PipelineSettings& settings,
                                     const ProgressCallback& progress) {
  const std::string where = document.path.string() + ": --view " + toString(request.view);
  if (!document.isSession() && (request.view == ViewKind::Trajectory || request.view == ViewKind::Merge))
    return Error(where + " needs a session directory (a single cloud has no trajectory and nothing to merge)");
  if (request.scan >= static_cast<int>(document.numScans()))
    return Error(where + ": no scan " + std::to_string(request.scan) + " (there are " +
                 std::to_string(document.numScans()) + ")");
  const PipelineResult* run = nullptr;
  if (auto it = runs.find(request.method); it != runs.end()) run = it->second.get();

  switch (request.view) {
    case ViewKind::Scan:
    case ViewKind::Ground: {
      const int index = std::max(request.scan, 0);
      Result<PointCloud> scan = classifiedScan(document, static_cast<std::size_t>(index), settings.ground, run);
      if (!scan) return scan.error();
      const std::vector<PointLabel> truth =
          document.isSession() ? document.session->scans[index].cloud_L.label : std::vector<PointLabel>{};
      const ColorMode fallback = request.view == ViewKind::Ground ? ColorMode::Class : ColorMode::Height;
      Scene scene = scanScene(*scan, index, request.color.value_or(fallback), truth);
      if (!document.isSession()) {
        scene.title = document.description;
        scene.clouds.front().legend = document.path.filename().string();
      }
      if (request.view == ViewKind::Ground) scene.title = "Ground separation, " + scene.title;
      return single(std::move(scene));
    }
    case ViewKind::Terrain: {
      if (!document.isSession()) {
        PointCloud ground = withLabel(document.cloud, PointLabel::Ground);
        Result<SurfaceTerrainModel> model = SurfaceTerrainModel::build(ground, RobotGeometry{}, settings.surface);
        if (!model) return model.error().withContext(where);
        TerrainSnapshot snapshot;
        snapshot.surface = std::make_shared<const SurfaceTerrainModel>(std::move(*model));
        Scene scene = terrainScene(snapshot, ground, {});
        scene.title = "Terrain model of " + document.path.filename().string();
        return single(std::move(scene));
      }
      const PipelineResult& r = runOf(runs, request.method);
      const TerrainSnapshot* snapshot = terrainSnapshotAt(r, request.scan);
      if (!snapshot) return Error(where + ": the " + toString(request.method) + " run built no terrain model");
      Result<PointCloud> scan = classifiedScan(document, snapshot->scan_index, settings.ground, &r);
      if (!scan) return scan.error();
      return single(terrainScene(*snapshot, withLabel(*scan, PointLabel::Ground), r.trajectory));
    }
    case ViewKind::Trajectory: {
      MethodRuns shown;
      for (LocalizationMethod m : methodsForView(document, request)) {
        runOf(runs, m);  // throws for a missing run
        shown[m] = runs.at(m);
      }
      return single(trajectoryScene(*document.session, shown));
    }
    case ViewKind::Merge: {
      const PipelineResult& r = runOf(runs, request.method);
      int source = request.scan;
      if (source < 0) {
        for (const ScanOutcome& s : r.scans)
          if (s.used && s.registration && source < 0) source = s.scan_index;
        if (source < 0) source = document.numScans() > 1 ? 1 : 0;
      }
      if (source == 0) return Error(where + ": scan 0 starts the map; choose --scan 1 or later");
      Result<MapBuilder> builder = mapBuilderFromRun(document.session, r, source, settings, progress);
      if (!builder) return builder.error().withContext(where);
      Result<MergeProposal> proposal = builder->propose(source, -1, progress);
      if (!proposal) return proposal.error().withContext(where);
      return mergeScenes(*proposal);
    }
    case ViewKind::Map: {
      if (!document.isSession()) {
        Scene scene;
        scene.title = document.description;
        CloudLayer layer;
        layer.name = "map";
        layer.legend = "cloud";
        layer.cloud = document.cloud;
        layer.color_mode = request.color.value_or(ColorMode::Class);
        scene.clouds.push_back(std::move(layer));
        return single(std::move(scene));
      }
      const PipelineResult& r = runOf(runs, request.method);
      return single(mapScene(r, request.method, document.session->markers, request.color.value_or(ColorMode::Class)));
    }
  }
  return Error(where + ": unknown view");
}

}  // namespace tilam::inspector

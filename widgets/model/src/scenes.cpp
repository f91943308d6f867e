#include "tilam/inspector/scenes.h"

#include <algorithm>
#include <cmath>

#include "scene_parts.h"
#include "tilam/core/format.h"
#include "tilam/core/pipeline/evaluation.h"
#include "tilam/core/rotation.h"
#include "tilam/core/terrain/observability.h"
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

constexpr int kHeadingsSampled = 36;  // over [0, pi), as observabilityMap's default

// 1 / sqrt(information), NaN where it tells nothing (or nothing is known): the surface's no-data colour.
double sigmaOrNaN(double information) {
  const double sigma = sigmaOfInformation(information);
  return std::isfinite(sigma) ? sigma : std::nan("");
}

// The predicted along-track sigma of one terrain constraint at each vertex of the snapshot's mesh (the surface
// model's vertices are its grid's nodes, terrainMesh), at the path's heading or, without a path, the worst one.
std::vector<double> constraintSigmas(const TerrainSnapshot& snapshot, const TerrainMesh& mesh, const Trajectory& path,
                                     const EkfSettings& ekf) {
  const HeadingFunction heading = nearestPoseHeading(path);
  std::vector<double> sigma(mesh.vertices_W.size(), std::nan(""));
  if (snapshot.surface) {
    // The worst heading is a search over headings: only wanted without a path.
    const ObservabilityMap map = observabilityMap(*snapshot.surface, heading, ekf, path.empty() ? kHeadingsSampled : 1);
    const std::vector<double>& information = path.empty() ? map.worst_along_information : map.along_information;
    for (std::size_t k = 0; k < sigma.size() && k < information.size(); ++k) sigma[k] = sigmaOrNaN(information[k]);
    return sigma;
  }
  for (std::size_t k = 0; k < sigma.size(); ++k) {
    const Eigen::Vector2d xy = mesh.vertices_W[k].head<2>();
    double information = std::nan("");
    if (!path.empty()) {
      if (auto o = terrainObservability(*snapshot.paper, xy, heading(xy), ekf)) information = o->along_information;
    } else if (auto range = alongInformationOverHeadings(*snapshot.paper, xy, ekf, kHeadingsSampled)) {
      information = range->worst;
    }
    sigma[k] = sigmaOrNaN(information);
  }
  return sigma;
}

// The largest eigenvalue of a symmetric 2 x 2 matrix (the upper triangle's off-diagonal), closed form.
double largestEigenvalue(const Eigen::Matrix2d& C) {
  const double mean = 0.5 * (C(0, 0) + C(1, 1)), half_diff = 0.5 * (C(0, 0) - C(1, 1));
  return mean + std::hypot(half_diff, C(0, 1));
}

}  // namespace

const char* toString(TerrainColoring coloring) {
  switch (coloring) {
    case TerrainColoring::Slope:
      return "slope";
    case TerrainColoring::Sigma:
      return "sigma";
  }
  return "?";
}

std::optional<TerrainColoring> terrainColoringFromString(const std::string& name) {
  for (TerrainColoring c : {TerrainColoring::Slope, TerrainColoring::Sigma})
    if (name == toString(c)) return c;
  return std::nullopt;
}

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

Scene terrainScene(const TerrainSnapshot& snapshot, const PointCloud& ground_W, const Trajectory& path,
                   TerrainColoring coloring, const EkfSettings& ekf) {
  Scene scene;
  const TerrainMesh mesh = snapshot.surface ? terrainMesh(*snapshot.surface) : terrainMesh(*snapshot.paper);
  SurfaceLayer surface = surfaceOf(mesh);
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
  if (coloring == TerrainColoring::Sigma) {
    // docs/method.md §Observability: what one constraint pins the along-track position to, the cross-track
    // held. A log ramp: the sigmas span decades (centimetres on a bump, metres on a gentle incline). The text
    // spells sigma out: VTK's fonts have no Greek.
    surface.values = constraintSigmas(snapshot, mesh, path, ekf);
    surface.legend = "terrain model: predicted along-track 1-sigma of one terrain constraint";
    surface.value_title = path.empty() ? "worst sigma (m, log)" : "sigma (m, log)";
    surface.value_min = kSigmaColorMinM;
    surface.value_max = kSigmaColorMaxM;
    surface.log_scale = true;
    surface.nan_legend = "no along-track information, or footprint not covered";
    std::vector<double> finite;
    for (double v : surface.values)
      if (std::isfinite(v)) finite.push_back(v);
    std::sort(finite.begin(), finite.end());
    // The legend says what it is; the caption line, short enough for a small view, gives the numbers.
    std::string line =
        "1-sigma of one constraint (" + std::string(path.empty() ? "worst heading" : "path's heading") + "): ";
    if (finite.empty()) {
      line += "none anywhere (the terrain tells nothing along track)";
    } else {
      line += formatFixed(finite.front(), 3) + " .. " + formatFixed(finite.back(), 2) + " m, median " +
              formatFixed(finite[finite.size() / 2], 3) + " m, " + thousands(finite.size()) + " of " +
              thousands(surface.values.size()) + " vertices";
    }
    scene.notes.push_back(line);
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

BandLayer sigmaBand(const PipelineResult& run, LocalizationMethod method) {
  BandLayer band;
  band.name = std::string("sigma band ") + toString(method);
  band.legend = methodName(method) + " ±1 sigma (EKF)";  // VTK's fonts have the plus-minus, no Greek
  band.color = methodColor(method);
  band.opacity = 0.4;
  const Trajectory& t = run.trajectory;
  if (t.empty() || run.position_covariance_xy_m2.size() != t.size()) return band;
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const Eigen::Vector3d x = t[k].T_W_B.translation();
    if (kept.empty() || (x - t[kept.back()].T_W_B.translation()).head<2>().norm() >= kSigmaBandSpacingM)
      kept.push_back(k);
  }
  if (kept.back() != t.size() - 1) kept.push_back(t.size() - 1);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    // The path's direction at the point: from the kept point before to the one after (one-sided at the ends);
    // the pose's heading where the path does not move.
    const Eigen::Vector3d before = t[kept[i == 0 ? 0 : i - 1]].T_W_B.translation();
    const Eigen::Vector3d after = t[kept[std::min(i + 1, kept.size() - 1)]].T_W_B.translation();
    Eigen::Vector2d direction = (after - before).head<2>();
    if (direction.norm() < 1e-9) {
      const double yaw = eulerFromRotation(t[kept[i]].T_W_B.linear()).yaw_rad;
      direction = Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    }
    direction.normalize();
    const Eigen::Vector3d normal(-direction.y(), direction.x(), 0.0);
    const double w = std::sqrt(std::max(0.0, largestEigenvalue(run.position_covariance_xy_m2[kept[i]])));
    const Eigen::Vector3d centre = t[kept[i]].T_W_B.translation();
    band.centre.push_back(centre);
    band.half_width_m.push_back(w);
    band.left.push_back(centre + w * normal);
    band.right.push_back(centre - w * normal);
  }
  return band;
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
  if (auto it = runs.find(LocalizationMethod::Tilam); it != runs.end() && it->second) {
    BandLayer band = sigmaBand(*it->second, LocalizationMethod::Tilam);
    if (!band.centre.empty()) {
      const auto [lo, hi] = std::minmax_element(band.half_width_m.begin(), band.half_width_m.end());
      scene.notes.push_back(band.legend + ": half-width sqrt(largest eigenvalue of the x-y covariance), " +
                            formatFixed(*lo, 3) + " .. " + formatFixed(*hi, 3) + " m (true scale)");
      scene.bands.push_back(std::move(band));
    }
  }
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
        Scene scene = terrainScene(snapshot, ground, {}, request.terrain_coloring, settings.ekf);
        scene.title = "Terrain model of " + document.path.filename().string();
        return single(std::move(scene));
      }
      const PipelineResult& r = runOf(runs, request.method);
      const TerrainSnapshot* snapshot = terrainSnapshotAt(r, request.scan);
      if (!snapshot) return Error(where + ": the " + toString(request.method) + " run built no terrain model");
      Result<PointCloud> scan = classifiedScan(document, snapshot->scan_index, settings.ground, &r);
      if (!scan) return scan.error();
      return single(terrainScene(*snapshot, withLabel(*scan, PointLabel::Ground), r.trajectory,
                                 request.terrain_coloring, r.settings.ekf));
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

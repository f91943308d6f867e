#pragma once
// The inspector's views as scenes (scene.h), built from a document and pipeline runs. Pure functions, no Qt:
// the CLI screenshot mode and the main window build the same scenes, and tests check them without a display.

#include <optional>
#include <string>
#include <vector>

#include "tilam/core/pipeline/map_builder.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/inspector/document.h"
#include "tilam/inspector/scene.h"

namespace tilam::inspector {

/// The views of `tilam-inspector --view` (paper figures in brackets).
enum class ViewKind {
  Scan,        ///< one scan, coloured by height (or the chosen mode)
  Ground,      ///< one scan's ground split, ground green and non-ground red (Fig. 3)
  Terrain,     ///< the terrain model fitted at a scan, coloured by slope or sigma, with the path over it (Fig. 8)
  Trajectory,  ///< the methods' trajectories against the ground-truth markers, TILAM's +-1 sigma band (Fig. 9-10)
  Merge,       ///< a scan and the map before and after ICP, side by side (Fig. 7)
  Map,         ///< the global map of a method with its trajectory (Fig. 11)
};

const char* toString(ViewKind view);  ///< "scan", "ground", "terrain", "trajectory", "merge", "map"
std::optional<ViewKind> viewKindFromString(const std::string& name);

/// What the Terrain view colours its surface by.
enum class TerrainColoring {
  Slope,  ///< the ground's inclination (deg)
  /// The predicted along-track 1-sigma of one terrain constraint at each node, 1 / sqrt(h^T I h) with I the
  /// constraint's information of (x, y) and h the run's heading there (terrain/observability.h,
  /// docs/method.md §Observability).
  Sigma,
};

const char* toString(TerrainColoring coloring);  ///< "slope", "sigma"
std::optional<TerrainColoring> terrainColoringFromString(const std::string& name);

/// The sigma colouring's range (m): a log10 ramp, clamped at its ends.
inline constexpr double kSigmaColorMinM = 0.05;
inline constexpr double kSigmaColorMaxM = 2.0;
/// The poses of the trajectory view's sigma band are at least this far apart (the trajectory has one per IMU
/// tick).
inline constexpr double kSigmaBandSpacingM = 0.5;

/// What to show. scan < 0: the view's default (Scan/Ground/Terrain: 0; Merge: the method's second used scan).
struct ViewRequest {
  ViewKind view = ViewKind::Map;
  int scan = -1;
  LocalizationMethod method = LocalizationMethod::Tilam;
  std::optional<ColorMode> color;                             ///< the cloud colour mode; default per view
  TerrainColoring terrain_coloring = TerrainColoring::Slope;  ///< the Terrain view's surface colours
};

/// Scan/Ground scene of one classified scan (classifiedScan()); `truth` = the scan's true labels if known.
Scene scanScene(const PointCloud& scan_W, int scan_index, ColorMode mode, const std::vector<PointLabel>& truth = {});

/// The terrain model of `snapshot` as a surface coloured by `coloring`, with the ground points it was fitted to
/// (optional) and the run's path over it. Sigma: the along-track 1-sigma of one constraint under `ekf`'s terrain
/// noise, at the heading of the path's nearest pose (nearestPoseHeading); with an empty path at the worst
/// heading (the smallest h^T I h over the headings), as the colour bar's title says. NaN (grey) where the model
/// does not cover the robot's footprint or the constraint tells nothing along track (a plane, a constant slope).
/// The surface model is sampled at its grid's nodes, the paper model at its triangles' corners.
Scene terrainScene(const TerrainSnapshot& snapshot, const PointCloud& ground_W, const Trajectory& path,
                   TerrainColoring coloring = TerrainColoring::Slope, const EkfSettings& ekf = {});

/// The predicted +-1 sigma band of a run: at its poses kSigmaBandSpacingM apart (and the last), half-width
/// sqrt(lambda_max(C)) with C the x-y position covariance at the pose (PipelineResult::position_covariance_xy_m2,
/// the smoothed one of a smoothed run): the horizontal 1-sigma corridor in the least certain direction, an upper
/// bound of the along- and cross-track sigmas. Empty (no centre points) when the run has no covariances.
BandLayer sigmaBand(const PipelineResult& run, LocalizationMethod method);

/// Every run's trajectory (TILAM solid, the others dashed) with TILAM's sigmaBand, the ground truth, the
/// markers, the TILAM map's non-ground points for context; from above.
Scene trajectoryScene(const Session& session, const MethodRuns& runs);

/// A merge proposal before (left) and after (right) ICP, with the quality numbers.
std::vector<Scene> mergeScenes(const MergeProposal& proposal);

/// The global map of `run` with its trajectory and the markers.
Scene mapScene(const PipelineResult& run, LocalizationMethod method, const std::vector<Marker>& markers,
               ColorMode mode);

/// The operator's map (MapBuilder): its merged scans coloured by `mode`, and the poses of the merged scans.
Scene interactiveMapScene(const MapBuilder& builder, ColorMode mode);

/// The methods a view needs runs of (Trajectory: all three; Scan/Ground: none; others: request.method).
std::vector<LocalizationMethod> methodsForView(const InspectorDocument& document, const ViewRequest& request);

/// Builds the scenes of `request` (one, two for Merge). `runs` must hold methodsForView(); the merge is
/// computed here (ICP). Errors: a view the document cannot show (a single cloud has no trajectory), a bad
/// scan index, a scan the method has no terrain model for, registration errors.
Result<std::vector<Scene>> buildView(const InspectorDocument& document, const MethodRuns& runs,
                                     const ViewRequest& request, const PipelineSettings& settings = {},
                                     const ProgressCallback& progress = {});

/// The terrain model `run` fitted at scan `scan`, or the last one it fitted before (scan < 0: its first); null
/// when the run built none.
const TerrainSnapshot* terrainSnapshotAt(const PipelineResult& run, int scan);

/// An interactive map started from a run: the scans `run` merged with an index below `merged_below`, at their
/// corrected poses, form the map; every other scan sits at the run's pose before ICP (or, for scans the run did
/// not use, its trajectory at the end of the scan's sweep). Ground split, ICP and map voxel from `settings`.
/// Errors: no scan below merged_below in the run's map, MapBuilder::create's.
Result<MapBuilder> mapBuilderFromRun(std::shared_ptr<const Session> session, const PipelineResult& run,
                                     int merged_below, const PipelineSettings& settings,
                                     const ProgressCallback& progress = {});

}  // namespace tilam::inspector

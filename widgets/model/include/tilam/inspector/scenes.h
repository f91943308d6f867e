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
  Terrain,     ///< the terrain model fitted at a scan, coloured by slope, with the path over it (Fig. 8)
  Trajectory,  ///< the methods' trajectories against the ground-truth markers, from above (Fig. 9-10)
  Merge,       ///< a scan and the map before and after ICP, side by side (Fig. 7)
  Map,         ///< the global map of a method with its trajectory (Fig. 11)
};

const char* toString(ViewKind view);  ///< "scan", "ground", "terrain", "trajectory", "merge", "map"
std::optional<ViewKind> viewKindFromString(const std::string& name);

/// What to show. scan < 0: the view's default (Scan/Ground/Terrain: 0; Merge: the method's second used scan).
struct ViewRequest {
  ViewKind view = ViewKind::Map;
  int scan = -1;
  LocalizationMethod method = LocalizationMethod::Tilam;
  std::optional<ColorMode> color;  ///< the cloud colour mode; default per view
};

/// Scan/Ground scene of one classified scan (classifiedScan()); `truth` = the scan's true labels if known.
Scene scanScene(const PointCloud& scan_W, int scan_index, ColorMode mode, const std::vector<PointLabel>& truth = {});

/// The terrain model of `snapshot` as a surface coloured by slope, with the ground points it was fitted to
/// (optional) and the run's path over it.
Scene terrainScene(const TerrainSnapshot& snapshot, const PointCloud& ground_W, const Trajectory& path);

/// Every run's trajectory (TILAM solid, the others dashed), the ground truth, the markers, the TILAM map's
/// non-ground points for context; from above.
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

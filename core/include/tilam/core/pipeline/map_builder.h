#pragma once
// The operator's map (the inspector's interactive ICP merge, docs/method.md §ICP mapping): the scans of a session
// placed at poses and merged one at a time. Each merge is a proposal -- the non-ground points of a scan registered
// against the non-ground points of the map or of one other scan, exactly as runPipeline registers a scan against its
// map -- that the operator inspects and then accepts (or forces) or drops. Accepts can be undone.
//
// Ground is separated once per scan, at its initial pose, as runPipeline does (sensor at T_W_B T_B_L, seed at
// the base origin); the split is kept when the scan moves. Scans are numbered by their position in
// session.scans; that number is the `line` of every map and scan cloud here.
//
// Threading: a MapBuilder is a value over immutable shared snapshots (docs/architecture.md §Threading). Copies are
// cheap, const members may run concurrently on any thread (a worker runs propose() on a copy while the GUI keeps its
// own), and accept()/undo() change only the object they are called on.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/progress.h"
#include "tilam/core/registration/registration.h"
#include "tilam/core/result.h"
#include "tilam/core/session.h"

namespace tilam {

/// Every knob of MapBuilder.
struct MapBuilderSettings {
  GroundFilterSettings ground;        ///< the ground split of every scan (at its initial pose)
  RegistrationSettings registration;  ///< every proposal, and its quality gate
  double map_voxel_m = 0.05;          ///< edge of the voxels that deduplicate map() (each class alone); 0 = none

  /// Ok, or an Error naming the first bad field (sub-structs prefixed by their name).
  [[nodiscard]] Status validate() const;
};

/// A registration of one scan against the map or against another scan, not yet committed.
struct MergeProposal {
  int source_scan = 0;
  int target_scan = -1;        ///< -1: the map of the merged scans (without the source); otherwise that scan alone
  std::uint64_t state_id = 0;  ///< the MapBuilder state it was computed from (accept() refuses it in any other)
  Eigen::Isometry3d T_W_B_before = Eigen::Isometry3d::Identity();  ///< the source's pose, the initial guess
  Eigen::Isometry3d T_W_B_after = Eigen::Isometry3d::Identity();   ///< the source's pose after ICP
  /// Its quality: converged, rms_m, inlier_ratio, accepted, rejection_reason. T_target_source is T_W_L.
  RegistrationResult registration;
  PointCloud source_before_W;  ///< every point of the source at T_W_B_before; label = ground split, line = index
  PointCloud source_after_W;   ///< the same at T_W_B_after
  /// The target: the map deduplicated by map_voxel_m (without the source when it is merged), or the target scan
  /// at its pose (all its points); label = ground split, line = scan index.
  PointCloud target_W;
  double seconds = 0.0;  ///< wall clock of propose()
};

namespace detail {
struct MapBuilderShared;
struct MapBuilderState;
}  // namespace detail

/// The operator's map: scans placed at poses, merged one at a time with ICP, undoable. A value type whose copies
/// are cheap (immutable shared state); const members are safe from any thread.
class MapBuilder {
 public:
  /// One initial T_W_B per session scan (e.g. a pipeline trajectory sampled at the scans, or ground truth).
  /// Classifies the ground of every scan once, at its initial pose; the scans in `initially_merged` (in that
  /// order; may be empty) start merged at their initial poses. `progress` is called per scan.
  /// Errors: a null session, a size mismatch, invalid settings, a non-finite pose or a scan that cannot be
  /// classified (its index named), an out-of-range or repeated merged index, cancellation.
  static Result<MapBuilder> create(std::shared_ptr<const Session> session, std::vector<Eigen::Isometry3d> T_W_B_initial,
                                   std::vector<int> initially_merged, const MapBuilderSettings& settings,
                                   const ProgressCallback& progress = {});

  // The accessors taking a scan index throw std::out_of_range for an index outside [0, numScans()).
  std::size_t numScans() const;
  bool isMerged(int scan) const;
  const std::vector<int>& mergedScans() const;    ///< in merge order (a re-placed scan keeps its place)
  std::optional<int> nextUnmergedScan() const;    ///< the smallest unmerged index
  const Eigen::Isometry3d& pose(int scan) const;  ///< T_W_B now (the initial pose until an accepted merge)
  std::vector<Eigen::Isometry3d> poses() const;   ///< pose() of every scan
  const std::vector<PointLabel>& groundLabels(int scan) const;  ///< the ground split, parallel to cloud_L
  PointCloud scanInWorld(int scan) const;  ///< all points at pose(scan); label = ground split, line = scan index
  /// The merged scans in W, deduplicated by map_voxel_m; label = ground split, line = scan index.
  const PointCloud& map() const;
  /// Identifies the current state: changes with every accept, undo() brings the previous one back. Unique among
  /// all states of all builders in the process, so a proposal never matches a state it was not computed from.
  std::uint64_t stateId() const;

  /// Registers scan `source_scan` (its non-ground points) against the non-ground points of the map
  /// (target_scan = -1: the merged scans other than the source, at their poses; needs at least one) or of scan
  /// `target_scan` at its pose, from the source's current pose. Errors: bad indices, source == target, an empty
  /// target, registration errors, cancellation through `progress`. A registration that fails the quality gate
  /// is NOT an error (proposal.registration.accepted = false). Thread-safe.
  Result<MergeProposal> propose(int source_scan, int target_scan, const ProgressCallback& progress = {}) const;

  /// Commits a proposal: the source takes T_W_B_after and joins the map (if it was merged already it is
  /// re-placed). Errors: a stale proposal (state_id is not stateId()), a registration that was not accepted
  /// unless `force`.
  [[nodiscard]] Status accept(const MergeProposal& proposal, bool force = false);
  /// Undoes the last accept; false when there is nothing to undo.
  bool undo();
  std::size_t undoDepth() const;  ///< accepts that undo() can take back

 private:
  MapBuilder(std::shared_ptr<const detail::MapBuilderShared> shared,
             std::shared_ptr<const detail::MapBuilderState> state);
  std::size_t checkedIndex(int scan) const;

  std::shared_ptr<const detail::MapBuilderShared> shared_;  // session, settings, ground split: fixed at create()
  std::shared_ptr<const detail::MapBuilderState> state_;    // poses, merged scans, map
  std::vector<std::shared_ptr<const detail::MapBuilderState>> undo_stack_;  // previous states, oldest first
};

}  // namespace tilam

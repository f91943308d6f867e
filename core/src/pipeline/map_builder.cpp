#include "tilam/core/pipeline/map_builder.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>

#include "../settings_check.h"
#include "map_util.h"

namespace tilam {
namespace detail {

// Fixed at create(): what every state of a builder and its copies shares.
struct MapBuilderShared {
  std::shared_ptr<const Session> session;
  MapBuilderSettings settings;
  std::vector<std::vector<PointLabel>> labels;  // ground split of each scan, parallel to its cloud_L
  std::vector<PointCloud> non_ground_L;         // the registration source of each scan

  const Eigen::Isometry3d& T_B_L() const { return session->manifest.robot.T_B_L; }
  const PointCloud& cloud_L(std::size_t scan) const { return session->scans[scan].cloud_L; }
};

// One immutable snapshot of the operator's map.
struct MapBuilderState {
  std::uint64_t id = 0;
  std::vector<Eigen::Isometry3d> T_W_B;
  std::vector<int> merged;      // in merge order
  std::vector<bool> is_merged;  // per scan
  PointCloud map_W;             // the merged scans, deduplicated
};

}  // namespace detail

namespace {

using core_detail::appendToMap;
using core_detail::deduplicate;
using core_detail::selectLabel;
using Shared = detail::MapBuilderShared;
using State = detail::MapBuilderState;

// Ids come from one process-wide counter, so that two builders (or two copies of one builder that have diverged)
// never give different states the same id.
std::uint64_t newStateId() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

std::string scanName(int scan) { return "scan " + std::to_string(scan); }

// Every point of scan `scan` at T_W_B; label = ground split, line = scan index.
PointCloud placeScan(const Shared& shared, int scan, const Eigen::Isometry3d& T_W_B) {
  const auto i = static_cast<std::size_t>(scan);
  PointCloud out;
  appendToMap(out, transformed(shared.cloud_L(i), T_W_B * shared.T_B_L()), shared.labels[i], scan);
  return out;
}

// The map of the scans `merged` but `excluded` at the poses T_W_B, deduplicated by the settings' voxel.
PointCloud buildMap(const Shared& shared, const std::vector<Eigen::Isometry3d>& T_W_B, const std::vector<int>& merged,
                    int excluded) {
  PointCloud map_W;
  for (int k : merged) {
    if (k == excluded) continue;
    const auto i = static_cast<std::size_t>(k);
    appendToMap(map_W, transformed(shared.cloud_L(i), T_W_B[i] * shared.T_B_L()), shared.labels[i], k);
  }
  if (shared.settings.map_voxel_m > 0.0 && !map_W.empty()) return deduplicate(map_W, shared.settings.map_voxel_m);
  return map_W;
}

}  // namespace

Status MapBuilderSettings::validate() const {
  if (Status s = ground.validate(); !s) return s.error().withContext("ground");
  if (Status s = registration.validate(); !s) return s.error().withContext("registration");
  return core_detail::requireNonNegative("map_voxel_m", map_voxel_m);
}

MapBuilder::MapBuilder(std::shared_ptr<const Shared> shared, std::shared_ptr<const State> state)
    : shared_(std::move(shared)), state_(std::move(state)) {}

Result<MapBuilder> MapBuilder::create(std::shared_ptr<const Session> session,
                                      std::vector<Eigen::Isometry3d> T_W_B_initial, std::vector<int> initially_merged,
                                      const MapBuilderSettings& settings, const ProgressCallback& progress) {
  if (!session) throw std::invalid_argument("MapBuilder::create: null session");
  if (Status s = settings.validate(); !s) return s.error().withContext("map builder settings");
  const std::size_t n = session->scans.size();
  if (T_W_B_initial.size() != n)
    return Error("map builder: " + std::to_string(T_W_B_initial.size()) + " initial poses for " + std::to_string(n) +
                 " scans");
  auto state = std::make_shared<State>();
  state->is_merged.assign(n, false);
  for (int k : initially_merged) {
    if (k < 0 || static_cast<std::size_t>(k) >= n)
      return Error("map builder: merged " + scanName(k) + " is out of range (the session has " + std::to_string(n) +
                   " scans)");
    if (state->is_merged[static_cast<std::size_t>(k)])
      return Error("map builder: " + scanName(k) + " is listed twice as merged");
    state->is_merged[static_cast<std::size_t>(k)] = true;
  }

  auto shared = std::make_shared<Shared>();
  shared->session = std::move(session);
  shared->settings = settings;
  const Eigen::Isometry3d T_B_L = shared->T_B_L();
  for (std::size_t i = 0; i < n; ++i) {
    const int scan = static_cast<int>(i);
    if (!reportProgress(progress, static_cast<double>(i) / static_cast<double>(n), "ground: " + scanName(scan)))
      return Error("map builder: cancelled at " + scanName(scan));
    const Eigen::Isometry3d& T_W_B = T_W_B_initial[i];
    if (!T_W_B.matrix().allFinite())
      return Error("map builder: " + scanName(scan) + ": the initial pose is not finite");
    // Ground separation in W at the initial pose, as runPipeline (eq. 4-5 need z up).
    const Eigen::Isometry3d T_W_L = T_W_B * T_B_L;
    const PointCloud& cloud_L = shared->cloud_L(i);
    Result<std::vector<PointLabel>> labels =
        classifyGround(transformed(cloud_L, T_W_L), T_W_L.translation(), T_W_B.translation(), settings.ground);
    if (!labels) return labels.error().withContext("map builder: " + scanName(scan) + ": ground separation");
    shared->non_ground_L.push_back(selectLabel(cloud_L, *labels, PointLabel::NonGround));
    shared->labels.push_back(std::move(labels).value());
  }
  if (!reportProgress(progress, 1.0, "map")) return Error("map builder: cancelled while building the map");

  state->id = newStateId();
  state->T_W_B = std::move(T_W_B_initial);
  state->merged = std::move(initially_merged);
  state->map_W = buildMap(*shared, state->T_W_B, state->merged, -1);
  return MapBuilder(std::move(shared), std::move(state));
}

std::size_t MapBuilder::checkedIndex(int scan) const {
  if (scan < 0 || static_cast<std::size_t>(scan) >= numScans())
    throw std::out_of_range("MapBuilder: " + scanName(scan) + " is out of range (" + std::to_string(numScans()) +
                            " scans)");
  return static_cast<std::size_t>(scan);
}

std::size_t MapBuilder::numScans() const { return shared_->labels.size(); }
bool MapBuilder::isMerged(int scan) const { return state_->is_merged[checkedIndex(scan)]; }
const std::vector<int>& MapBuilder::mergedScans() const { return state_->merged; }

std::optional<int> MapBuilder::nextUnmergedScan() const {
  for (std::size_t i = 0; i < numScans(); ++i)
    if (!state_->is_merged[i]) return static_cast<int>(i);
  return std::nullopt;
}

const Eigen::Isometry3d& MapBuilder::pose(int scan) const { return state_->T_W_B[checkedIndex(scan)]; }
std::vector<Eigen::Isometry3d> MapBuilder::poses() const { return state_->T_W_B; }
const std::vector<PointLabel>& MapBuilder::groundLabels(int scan) const { return shared_->labels[checkedIndex(scan)]; }

PointCloud MapBuilder::scanInWorld(int scan) const {
  const std::size_t i = checkedIndex(scan);
  return placeScan(*shared_, scan, state_->T_W_B[i]);
}

const PointCloud& MapBuilder::map() const { return state_->map_W; }
std::uint64_t MapBuilder::stateId() const { return state_->id; }

Result<MergeProposal> MapBuilder::propose(int source_scan, int target_scan, const ProgressCallback& progress) const {
  const auto start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(numScans());
  if (source_scan < 0 || source_scan >= n)
    return Error("merge: source " + scanName(source_scan) + " is out of range (" + std::to_string(n) + " scans)");
  if (target_scan < -1 || target_scan >= n)
    return Error("merge: target " + scanName(target_scan) + " is out of range (" + std::to_string(n) +
                 " scans; -1 for the map)");
  if (source_scan == target_scan) return Error("merge: " + scanName(source_scan) + " cannot be its own target");
  const std::string where = "merge of " + scanName(source_scan) + " against " +
                            (target_scan < 0 ? std::string("the map") : scanName(target_scan));
  if (!reportProgress(progress, 0.0, "merge: target")) return Error(where + ": cancelled");

  // The ICP target: the non-ground points of the map (the merged scans but the source) or of the target scan, in
  // W at their current poses -- runPipeline's target.
  const State& state = *state_;
  const Eigen::Isometry3d T_B_L = shared_->T_B_L();
  std::vector<int> target_scans;
  if (target_scan >= 0) {
    target_scans.push_back(target_scan);
  } else {
    for (int k : state.merged)
      if (k != source_scan) target_scans.push_back(k);
    if (target_scans.empty()) return Error(where + ": no scan other than the source is merged");
  }
  PointCloud target_non_ground_W;
  for (int k : target_scans) {
    const auto i = static_cast<std::size_t>(k);
    const Eigen::Isometry3d T_W_L = state.T_W_B[i] * T_B_L;
    for (const Eigen::Vector3d& p : shared_->non_ground_L[i].points) target_non_ground_W.points.push_back(T_W_L * p);
  }
  if (target_non_ground_W.empty()) return Error(where + ": the target has no non-ground points");

  // ICP of the source's non-ground points (in L) from T_W_L = T_W_B T_B_L.
  const auto source = static_cast<std::size_t>(source_scan);
  MergeProposal proposal;
  proposal.source_scan = source_scan;
  proposal.target_scan = target_scan;
  proposal.state_id = state.id;
  proposal.T_W_B_before = state.T_W_B[source];
  Result<RegistrationResult> reg =
      registerClouds(target_non_ground_W, shared_->non_ground_L[source], proposal.T_W_B_before * T_B_L,
                     shared_->settings.registration, progress);
  if (!reg) return reg.error().withContext(where);
  proposal.registration = std::move(reg).value();
  proposal.T_W_B_after = proposal.registration.T_target_source * T_B_L.inverse();

  proposal.source_before_W = placeScan(*shared_, source_scan, proposal.T_W_B_before);
  proposal.source_after_W = placeScan(*shared_, source_scan, proposal.T_W_B_after);
  if (target_scan >= 0) {
    proposal.target_W = placeScan(*shared_, target_scan, state.T_W_B[static_cast<std::size_t>(target_scan)]);
  } else {
    proposal.target_W =
        state.is_merged[source] ? buildMap(*shared_, state.T_W_B, state.merged, source_scan) : state.map_W;
  }
  proposal.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return proposal;
}

Status MapBuilder::accept(const MergeProposal& proposal, bool force) {
  const State& state = *state_;
  const std::string where = "accepting the merge of " + scanName(proposal.source_scan);
  if (proposal.state_id != state.id)
    return Error(where + ": the proposal is stale (computed from state " + std::to_string(proposal.state_id) +
                 ", the map is at state " + std::to_string(state.id) + "); propose it again");
  if (proposal.source_scan < 0 || static_cast<std::size_t>(proposal.source_scan) >= numScans())
    return Error(where + ": the scan is out of range");
  if (!proposal.registration.accepted && !force)
    return Error(where + ": the registration failed its quality gate (" + proposal.registration.rejection_reason +
                 "); force to merge anyway");
  if (!proposal.T_W_B_after.matrix().allFinite()) return Error(where + ": the pose is not finite");

  const auto source = static_cast<std::size_t>(proposal.source_scan);
  auto next = std::make_shared<State>();
  next->id = newStateId();
  next->T_W_B = state.T_W_B;
  next->T_W_B[source] = proposal.T_W_B_after;
  next->merged = state.merged;
  next->is_merged = state.is_merged;
  if (!state.is_merged[source]) {
    next->merged.push_back(proposal.source_scan);
    next->is_merged[source] = true;
  }
  if (!state.is_merged[source] && shared_->settings.map_voxel_m == 0.0) {
    // Without deduplication a new scan is only appended.
    next->map_W = state.map_W;
    appendToMap(next->map_W, transformed(shared_->cloud_L(source), proposal.T_W_B_after * shared_->T_B_L()),
                shared_->labels[source], proposal.source_scan);
  } else {
    next->map_W = buildMap(*shared_, next->T_W_B, next->merged, -1);
  }
  undo_stack_.push_back(std::move(state_));
  state_ = std::move(next);
  return Status::ok();
}

bool MapBuilder::undo() {
  if (undo_stack_.empty()) return false;
  state_ = std::move(undo_stack_.back());
  undo_stack_.pop_back();
  return true;
}

std::size_t MapBuilder::undoDepth() const { return undo_stack_.size(); }

}  // namespace tilam

#pragma once
// What the inspector holds and decides, without Qt or VTK: the open document and its method runs, the view
// it shows, the operator's merge session (MapBuilder, pending proposal, accept/force/reject/undo), and the
// export jobs. The Qt controllers (widgets/) only ask this model, run its jobs on their worker thread and show
// the outcome. A robot watched live feeds its own model, LiveModel (live_model.h), not this one.
//
// Threading: an InspectorModel and a MergeSession belong to one thread (the GUI's). Work that takes long is
// split into a job made on that thread (a value that copies or shares immutable inputs), run on any thread,
// and an outcome handed back to the owning thread.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "tilam/core/pipeline/map_builder.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/inspector/document.h"
#include "tilam/inspector/scenes.h"

namespace tilam::inspector {

/// The methods the inspector runs on a session, in the order it runs them.
inline constexpr LocalizationMethod kInspectorMethods[] = {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam,
                                                           LocalizationMethod::Odometry};

/// Why an operation was not started or not committed: a dialog title and its text. Functions that can refuse
/// return std::variant<T, Refusal> (or std::optional<Refusal> when they produce nothing).
struct Refusal {
  std::string title;
  std::string message;
};

/// Where a run the inspector shows came from: read from the session's results/<variant>/ (written by
/// `tilam process`), or run when the session was opened or re-run.
struct RunOrigin {
  bool stored = false;
  std::string variant;              ///< results directory name (runVariantName of the settings)
  std::filesystem::path directory;  ///< SESSION/results/<variant>, where stored results were looked for
  std::string written_utc;          ///< stored: report.json's modification time, "YYYY-MM-DD HH:MM:SS UTC"
  std::string reason;               ///< run: why the stored results were not used ("no results/<variant>", ...)
};
/// One per run of a MethodRuns.
using RunOrigins = std::map<LocalizationMethod, RunOrigin>;

/// The log line of an open: "opened stored results (tilam, icp-slam, odometry) written <oldest>[ to <newest>]",
/// "ran tilam (<reason>), icp-slam (<reason>), ...", or both parts joined by "; ". Empty for no origins (a cloud
/// file).
std::string describeOrigins(const RunOrigins& origins);

/// The stored run of `settings.method` on a session document: readRunResults of
/// SESSION/results/<runVariantName(settings)>, refused (with the reason in origin.reason) when the directory is
/// missing or unreadable, when session.json is newer than its report.json (stale), when a setting report.json
/// stores differs from `settings`, or when it lists a scan the session does not have. `origin` is filled either
/// way. Any thread.
std::shared_ptr<const PipelineResult> loadStoredRun(const InspectorDocument& document, const PipelineSettings& settings,
                                                    RunOrigin& origin);

/// An open document and the runs made on it.
struct OpenedDocument {
  std::shared_ptr<const InspectorDocument> document;
  MethodRuns runs;     ///< one per kInspectorMethods for a session; empty for a cloud file
  RunOrigins origins;  ///< one per run: stored or run, and why
};

/// Runs every kInspectorMethods on a session document with `settings` (method replaced); progress spans
/// [0, 1], a third per method, each step prefixed with the method's name. Errors: runMethod's.
/// Any thread.
Result<MethodRuns> runInspectorMethods(const InspectorDocument& document, const PipelineSettings& settings,
                                       const ProgressCallback& progress = {});

/// Opens `path` (openDocument, the ground split of `settings`) and, for a session, takes each method's stored
/// run (loadStoredRun; `use_stored` false: none) and runs the methods without one: the first half of the
/// progress opens, the second half loads and runs. Errors name the path: "Cannot open <path>" (opening) or
/// "Cannot process <path>" (a run) as the refusal title, the cause as its text. Any thread.
std::variant<OpenedDocument, Refusal> openAndRun(const std::filesystem::path& path, const PipelineSettings& settings,
                                                 const ProgressCallback& progress = {}, bool use_stored = true);

/// Which merge controls can be used now (the Merge panel's buttons and menu entries).
struct MergeControls {
  bool propose = false;  ///< "Next scan into the map" and "Merge scan into target"
  bool accept = false;
  bool reject = false;
  bool undo = false;
  friend bool operator==(const MergeControls& a, const MergeControls& b) {
    return a.propose == b.propose && a.accept == b.accept && a.reject == b.reject && a.undo == b.undo;
  }
};

/// A proposal to compute: the inputs copied on the owning thread (runProposal reads nothing else).
struct ProposalJob {
  std::shared_ptr<const InspectorDocument> document;
  std::shared_ptr<const PipelineResult> start_run;  ///< the TILAM run the interactive map starts from
  std::optional<MapBuilder> builder;                ///< the map so far; empty: created from start_run
  PipelineSettings settings;
  int source = -1;  ///< the scan to register; < 0: the smallest unmerged one
  int target = -1;  ///< the scan to register against; < 0: the interactive map
};

/// A computed proposal and the map it was computed on (the map just created when there was none).
struct ProposalOutcome {
  MapBuilder builder;
  MergeProposal proposal;
};

/// An accept to compute: MapBuilder::accept re-deduplicates the map, which takes a while on large maps.
struct AcceptJob {
  MapBuilder builder;  ///< a copy of the session's map, changed by runAccept
  MergeProposal proposal;
  bool force = false;
};

/// The operator's merge session over one document: the interactive map (started from the TILAM run when the
/// first proposal is made), at most one pending proposal, and the text the Merge panel shows. Owning thread only;
/// the run* functions are static and run on any thread.
class MergeSession {
 public:
  /// Forgets the map and the proposal (a new document is open).
  void reset();

  const std::optional<MapBuilder>& builder() const { return builder_; }
  const std::optional<MergeProposal>& pending() const { return pending_; }
  /// The Merge panel's text: "No merge pending." at first, then the outcome of the last operation.
  const std::string& statusText() const { return status_; }

  /// The controls that can be used: proposing needs a session of at least two scans and no pending proposal,
  /// accept and reject a pending proposal, undo an accepted merge and no pending proposal; none while `busy`
  /// (background work runs).
  MergeControls controls(const InspectorDocument* document, bool busy) const;

  /// Checks and copies the inputs of a proposal of scan `source` (< 0: the smallest unmerged scan) against scan
  /// `target` (< 0: the interactive map). Refused: no session, a pending proposal, no TILAM run in `runs`,
  /// every scan merged already (source < 0 only).
  std::variant<ProposalJob, Refusal> prepareProposal(std::shared_ptr<const InspectorDocument> document,
                                                     const MethodRuns& runs, const PipelineSettings& settings,
                                                     int source, int target) const;
  /// Creates the map if the job has none (the TILAM run's scan 0 merged, every other scan at the run's pose
  /// before ICP, mapBuilderFromRun) and registers the source. Errors: creation, every scan merged, propose's.
  static Result<ProposalOutcome> runProposal(const ProposalJob& job, const ProgressCallback& progress = {});
  /// Makes `outcome` the pending proposal and its map the session's map. Refused when the session changed since
  /// `job` was prepared (a proposal of another state, another proposal pending): the session stays as it was.
  std::optional<Refusal> setProposal(const ProposalJob& job, ProposalOutcome outcome);

  /// True when accepting the pending proposal needs `force` (the quality gate rejected it): ask the operator.
  bool acceptNeedsForce() const;
  /// The pending proposal's inputs for runAccept. Refused: nothing pending, or a gate-rejected proposal without
  /// `force`.
  std::variant<AcceptJob, Refusal> prepareAccept(bool force) const;
  /// MapBuilder::accept on the job's copy; returns the changed map. Errors: a stale proposal, an unforced
  /// rejected one.
  static Result<MapBuilder> runAccept(AcceptJob job, const ProgressCallback& progress = {});
  /// Commits an accepted map: the proposal is no longer pending. Refused (the session unchanged) when the
  /// session is not in the state `job` was prepared from.
  std::optional<Refusal> setAccepted(const AcceptJob& job, MapBuilder accepted);

  /// Drops the pending proposal; the map stays as it was. False when nothing was pending.
  bool reject();
  /// Takes back the last accepted merge. False (nothing changes) with a proposal pending or nothing to undo.
  bool undo();

  /// The Merge panel's text for a proposal: scan, target, convergence, iterations, RMS, inliers, gate verdict.
  static std::string proposalText(const MergeProposal& proposal);

 private:
  std::optional<MapBuilder> builder_;
  std::optional<MergeProposal> pending_;
  std::string status_ = "No merge pending.";
};

/// A write to run on any thread: what it writes, and the log line it leaves when done.
struct ExportJob {
  std::string title;                                   ///< "Exporting the map", ...
  std::function<Status(const ProgressCallback&)> run;  ///< writes atomically: a failure leaves old files as they were
  std::string done_message;                            ///< "wrote <path> (<n> points)", ...
};

/// The inspector's state: the open document, its runs, the view shown, the merge session. Owning thread only.
class InspectorModel {
 public:
  /// Shows `opened` from now on: a new document, its runs and their origins, no interactive map.
  void open(OpenedDocument opened);
  /// Replaces the runs (a re-run with other parameters; every origin becomes "run"); the merge session stays.
  void setRuns(MethodRuns runs);
  /// Where each run came from (stored results or a run).
  const RunOrigins& origins() const { return origins_; }

  const InspectorDocument* document() const { return document_.get(); }
  const std::shared_ptr<const InspectorDocument>& sharedDocument() const { return document_; }
  const MethodRuns& runs() const { return runs_; }
  /// The run of `method`, or null.
  const PipelineResult* run(LocalizationMethod method) const;
  /// Refused: no session open. Otherwise a copy of the document's handle for runInspectorMethods.
  std::variant<std::shared_ptr<const InspectorDocument>, Refusal> prepareRerun(const PipelineSettings& settings) const;

  MergeSession& merge() { return merge_; }
  const MergeSession& merge() const { return merge_; }

  /// The view shown last (its scan is the one the exports and the profile refer to).
  const ViewRequest& view() const { return view_; }
  void setView(const ViewRequest& view) { view_ = view; }
  /// Whether the operator's interactive map is shown (then the map export writes it).
  bool showingInteractiveMap() const { return showing_interactive_map_; }
  void setShowingInteractiveMap(bool shown) { showing_interactive_map_ = shown; }
  /// The scan a Merge view request proposes: `scan` when it is at least 1, else -1 (the next unmerged scan).
  static int mergeViewSource(int scan) { return scan >= 1 ? scan : -1; }

  // The export jobs. Each picks its data now (on the owning thread) and writes when run; refused when there is
  // nothing to write.
  /// The interactive map when it is shown, else the map of the run of `method`, else the open cloud; PCD (with
  /// a `ground` field), PLY, XYZ, CSV by the extension.
  std::variant<ExportJob, Refusal> mapExport(const std::filesystem::path& path, LocalizationMethod method) const;
  /// The trajectory of the run of `method`: .tum, .kitti, .csv.
  std::variant<ExportJob, Refusal> trajectoryExport(const std::filesystem::path& path, LocalizationMethod method) const;
  /// The TILAM terrain model at the shown scan (terrainSnapshotAt): JSON with its PNGs, and a GeoTIFF height
  /// map (.tif next to it) for surface models.
  std::variant<ExportJob, Refusal> terrainExport(const std::filesystem::path& path) const;
  /// The report of the run of `method` as Markdown, linking the figures `profile_png` and `view_png` (written
  /// by the caller beside `path`).
  std::variant<ExportJob, Refusal> reportExport(const std::filesystem::path& path, LocalizationMethod method,
                                                const std::filesystem::path& profile_png,
                                                const std::filesystem::path& view_png) const;
  /// Whether a report can be exported (a session with a run of `method`); the caller draws its figures first.
  bool canExportReport(LocalizationMethod method) const;

 private:
  std::shared_ptr<const InspectorDocument> document_;
  MethodRuns runs_;
  RunOrigins origins_;
  MergeSession merge_;
  ViewRequest view_;
  bool showing_interactive_map_ = false;
};

}  // namespace tilam::inspector

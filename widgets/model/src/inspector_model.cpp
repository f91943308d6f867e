#include "tilam/inspector/inspector_model.h"

#include <utility>

#include "tilam/core/format.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/terrain_export.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/trajectory_export.h"

namespace tilam::inspector {

Result<MethodRuns> runInspectorMethods(const InspectorDocument& document, const PipelineSettings& settings,
                                       const ProgressCallback& progress) {
  constexpr double kShare = 1.0 / std::size(kInspectorMethods);
  MethodRuns runs;
  int k = 0;
  for (LocalizationMethod m : kInspectorMethods) {
    PipelineSettings s = settings;
    s.method = m;
    const double base = k++ * kShare;
    Result<std::shared_ptr<const PipelineResult>> r = runMethod(document, s, [&](double f, std::string_view step) {
      return reportProgress(progress, base + f * kShare, std::string(toString(m)) + ": " + std::string(step));
    });
    if (!r) return r.error();
    runs[m] = *r;
  }
  return runs;
}

std::variant<OpenedDocument, Refusal> openAndRun(const std::filesystem::path& path, const PipelineSettings& settings,
                                                 const ProgressCallback& progress) {
  Result<InspectorDocument> doc = openDocument(
      path, settings.ground, [&](double f, std::string_view s) { return reportProgress(progress, 0.5 * f, s); });
  if (!doc) return Refusal{"Cannot open " + path.string(), doc.message()};
  OpenedDocument opened;
  opened.document = std::make_shared<const InspectorDocument>(std::move(*doc));
  if (opened.document->isSession()) {
    Result<MethodRuns> runs = runInspectorMethods(*opened.document, settings, [&](double f, std::string_view s) {
      return reportProgress(progress, 0.5 + 0.5 * f, s);
    });
    if (!runs) return Refusal{"Cannot process " + path.string(), runs.message()};
    opened.runs = std::move(*runs);
  }
  return opened;
}

void MergeSession::reset() {
  builder_.reset();
  pending_.reset();
  status_ = "No merge pending.";
}

MergeControls MergeSession::controls(const InspectorDocument* document, bool busy) const {
  MergeControls c;
  if (busy) return c;
  const bool session = document && document->isSession() && document->numScans() > 1;
  c.propose = session && !pending_;
  c.accept = pending_.has_value();
  c.reject = pending_.has_value();
  c.undo = !pending_ && builder_ && builder_->undoDepth() > 0;
  return c;
}

std::variant<ProposalJob, Refusal> MergeSession::prepareProposal(std::shared_ptr<const InspectorDocument> document,
                                                                 const MethodRuns& runs,
                                                                 const PipelineSettings& settings, int source,
                                                                 int target) const {
  if (!document || !document->isSession()) return Refusal{"Nothing to merge", "Open a session first."};
  if (pending_) return Refusal{"A merge is pending", "Accept or reject the pending merge first."};
  const auto tilam = runs.find(LocalizationMethod::Tilam);
  if (tilam == runs.end() || !tilam->second)
    return Refusal{"Nothing to merge", "The session has no TILAM run to start the map from."};
  if (source < 0 && builder_ && !builder_->nextUnmergedScan())
    return Refusal{"Nothing to merge", "Every scan is in the interactive map."};
  return ProposalJob{std::move(document), tilam->second, builder_, settings, source, target};
}

Result<ProposalOutcome> MergeSession::runProposal(const ProposalJob& job, const ProgressCallback& progress) {
  std::optional<MapBuilder> builder = job.builder;
  if (!builder) {
    // The interactive map starts as the TILAM run's first scan; every other scan at its pose before ICP.
    Result<MapBuilder> created = mapBuilderFromRun(job.document->session, *job.start_run, 1, job.settings, progress);
    if (!created) return created.error();
    builder = std::move(*created);
  }
  int source = job.source;
  if (source < 0) {
    const std::optional<int> next = builder->nextUnmergedScan();
    if (!next) return Error("every scan is merged");
    source = *next;
  }
  Result<MergeProposal> proposal = builder->propose(source, job.target, progress);
  if (!proposal) return proposal.error();
  return ProposalOutcome{std::move(*builder), std::move(*proposal)};
}

std::optional<Refusal> MergeSession::setProposal(const ProposalJob& job, ProposalOutcome outcome) {
  const bool same_map = job.builder ? builder_ && builder_->stateId() == job.builder->stateId() : !builder_;
  if (pending_ || !same_map)
    return Refusal{"Merge dropped", "The interactive map changed while the merge was computed; propose it again."};
  builder_ = std::move(outcome.builder);
  pending_ = std::move(outcome.proposal);
  status_ = proposalText(*pending_);
  return std::nullopt;
}

bool MergeSession::acceptNeedsForce() const { return pending_ && !pending_->registration.accepted; }

std::variant<AcceptJob, Refusal> MergeSession::prepareAccept(bool force) const {
  if (!pending_ || !builder_) return Refusal{"Nothing to accept", "No merge is pending."};
  if (!pending_->registration.accepted && !force)
    return Refusal{"Accept a rejected merge?",
                   "The quality gate rejected this registration (" + pending_->registration.rejection_reason + ")."};
  return AcceptJob{*builder_, *pending_, force};
}

Result<MapBuilder> MergeSession::runAccept(AcceptJob job, const ProgressCallback&) {
  TILAM_RETURN_IF_ERROR(job.builder.accept(job.proposal, job.force));
  return std::move(job.builder);
}

std::optional<Refusal> MergeSession::setAccepted(const AcceptJob& job, MapBuilder accepted) {
  const std::uint64_t from = job.proposal.state_id;
  if (!pending_ || pending_->state_id != from || !builder_ || builder_->stateId() != from)
    return Refusal{"Cannot accept the merge", "The interactive map changed while the merge was accepted."};
  builder_ = std::move(accepted);
  pending_.reset();
  status_ = "Scan " + std::to_string(job.proposal.source_scan) + " merged. " +
            std::to_string(builder_->mergedScans().size()) + " scans in the map.";
  return std::nullopt;
}

bool MergeSession::reject() {
  if (!pending_) return false;
  pending_.reset();
  status_ = "Merge rejected; the map is unchanged.";
  return true;
}

bool MergeSession::undo() {
  if (pending_ || !builder_ || !builder_->undo()) return false;
  status_ = "Last merge undone. " + std::to_string(builder_->mergedScans().size()) + " scans in the map.";
  return true;
}

std::string MergeSession::proposalText(const MergeProposal& p) {
  const RegistrationResult& r = p.registration;
  return "Scan " + std::to_string(p.source_scan) + " into " +
         (p.target_scan < 0 ? std::string("the map") : "scan " + std::to_string(p.target_scan)) + ": " +
         (r.converged ? "converged" : "not converged") + ", " + std::to_string(r.iterations) + " iterations, RMS " +
         formatFixed(r.rms_m, 3) + " m, inliers " + formatFixed(100.0 * r.inlier_ratio, 1) + " %, " +
         (r.accepted ? std::string("accepted by the quality gate") : "rejected: " + r.rejection_reason);
}

void InspectorModel::open(OpenedDocument opened) {
  document_ = std::move(opened.document);
  runs_ = std::move(opened.runs);
  merge_.reset();
  showing_interactive_map_ = false;
}

void InspectorModel::setRuns(MethodRuns runs) { runs_ = std::move(runs); }

const PipelineResult* InspectorModel::run(LocalizationMethod method) const {
  const auto it = runs_.find(method);
  return it == runs_.end() ? nullptr : it->second.get();
}

std::variant<std::shared_ptr<const InspectorDocument>, Refusal> InspectorModel::prepareRerun(
    const PipelineSettings& settings) const {
  if (!document_ || !document_->isSession()) return Refusal{"Nothing to re-run", "Open a session first."};
  if (Status s = settings.validate(); !s) return Refusal{"Invalid parameters", s.message()};
  return document_;
}

std::variant<ExportJob, Refusal> InspectorModel::mapExport(const std::filesystem::path& path,
                                                           LocalizationMethod method) const {
  PointCloud map;
  if (showing_interactive_map_ && merge_.builder())
    map = merge_.builder()->map();
  else if (const PipelineResult* r = run(method))
    map = r->map_W;
  else if (document_)
    map = document_->cloud;
  if (map.empty()) return Refusal{"Nothing to export", "No map is open."};
  const std::string done = "wrote " + path.string() + " (" + std::to_string(map.size()) + " points)";
  return ExportJob{"Exporting the map",
                   [path, map = std::move(map)](const ProgressCallback&) {
                     CloudWriteOptions options;
                     options.label_field = LabelField::Ground;
                     return writePointCloud(path, map, options);
                   },
                   done};
}

std::variant<ExportJob, Refusal> InspectorModel::trajectoryExport(const std::filesystem::path& path,
                                                                  LocalizationMethod method) const {
  const PipelineResult* r = run(method);
  if (!r) return Refusal{"Nothing to export", "No trajectory: open a session."};
  const std::optional<TrajectoryFormat> format = trajectoryFormatFromPath(path);
  if (!format) return Refusal{"Export failed", path.string() + ": use .tum, .kitti or .csv"};
  return ExportJob{
      "Exporting the trajectory",
      [path, t = r->trajectory, f = *format](const ProgressCallback&) { return writeTrajectory(path, t, f); },
      "wrote " + path.string()};
}

std::variant<ExportJob, Refusal> InspectorModel::terrainExport(const std::filesystem::path& path) const {
  const PipelineResult* r = run(LocalizationMethod::Tilam);
  const TerrainSnapshot* at = r ? terrainSnapshotAt(*r, view_.scan) : nullptr;
  if (!at) return Refusal{"Nothing to export", "No terrain model."};
  return ExportJob{"Exporting the terrain model",
                   [path, snapshot = *at](const ProgressCallback&) {
                     Status s = snapshot.surface ? writeTerrainModel(path, *snapshot.surface)
                                                 : writeTerrainModel(path, *snapshot.paper);
                     if (s && snapshot.surface) {
                       std::filesystem::path tiff = path;
                       s = writeTerrainHeightTiff(tiff.replace_extension(".tif"), *snapshot.surface);
                     }
                     return s;
                   },
                   "wrote " + path.string() + " with its images"};
}

bool InspectorModel::canExportReport(LocalizationMethod method) const {
  return document_ && document_->isSession() && run(method) != nullptr;
}

std::variant<ExportJob, Refusal> InspectorModel::reportExport(const std::filesystem::path& path,
                                                              LocalizationMethod method,
                                                              const std::filesystem::path& profile_png,
                                                              const std::filesystem::path& view_png) const {
  if (!canExportReport(method)) return Refusal{"Nothing to export", "No run: open a session."};
  return ExportJob{"Exporting the report",
                   [path, doc = document_, result = runs_.at(method), profile = profile_png.filename().string(),
                    view = view_png.filename().string()](const ProgressCallback&) {
                     std::string text = formatReportMarkdown(makeReport(*doc->session, *result));
                     text +=
                         "\n## Figures\n\n![Pitch and roll along the path](" + profile + ")\n\n![View](" + view + ")\n";
                     return writeFileAtomically(path, text);
                   },
                   "wrote " + path.string() + " and its figures"};
}

}  // namespace tilam::inspector

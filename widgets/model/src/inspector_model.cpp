#include "tilam/inspector/inspector_model.h"

#include <ctime>
#include <system_error>
#include <utility>

#include <sys/stat.h>

#include "tilam/core/format.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/session_store.h"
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

namespace {

namespace fs = std::filesystem;

// The first setting report.json stores that differs between a stored run and the one asked for, or "".
std::string settingsDifference(const PipelineSettings& stored, const PipelineSettings& wanted) {
  const auto number = [](const char* name, double a, double b) {
    return a == b ? std::string()
                  : std::string(name) + " " + formatCompact(a) + " there, " + formatCompact(b) + " here";
  };
  const auto text = [](const char* name, const char* a, const char* b) {
    return std::string(a) == b ? std::string() : std::string(name) + " " + a + " there, " + b + " here";
  };
  const auto flag = [](const char* name, bool a, bool b) {
    return a == b ? std::string() : std::string(name) + (a ? " on there, off here" : " off there, on here");
  };
  const GroundFilterSettings& sg = stored.ground;
  const GroundFilterSettings& wg = wanted.ground;
  const std::string differences[] = {
      text("method", toString(stored.method), toString(wanted.method)),
      text("terrain model", toString(stored.terrain), toString(wanted.terrain)),
      flag("terrain update", stored.terrain_update, wanted.terrain_update),
      number("tilam_spacing_m", stored.tilam_spacing_m, wanted.tilam_spacing_m),
      number("icp_slam_spacing_m", stored.icp_slam_spacing_m, wanted.icp_slam_spacing_m),
      number("scan_spacing_tolerance", stored.scan_spacing_tolerance, wanted.scan_spacing_tolerance),
      number("initial_position_error_m.x", stored.initial_position_error_m.x(), wanted.initial_position_error_m.x()),
      number("initial_position_error_m.y", stored.initial_position_error_m.y(), wanted.initial_position_error_m.y()),
      number("initial_position_error_m.z", stored.initial_position_error_m.z(), wanted.initial_position_error_m.z()),
      text("registration metric", toString(stored.registration.metric), toString(wanted.registration.metric)),
      number("registration voxel_size_m", stored.registration.voxel_size_m, wanted.registration.voxel_size_m),
      number("map_voxel_m", stored.map_voxel_m, wanted.map_voxel_m),
      number("terrain_radius_m", stored.terrain_radius_m, wanted.terrain_radius_m),
      number("terrain_voxel_m", stored.terrain_voxel_m, wanted.terrain_voxel_m),
      number("registration_target_margin_m", stored.registration_target_margin_m, wanted.registration_target_margin_m),
      number("ground limit_dz_m", sg.limit_dz_m, wg.limit_dz_m),
      number("ground limit_slope", sg.limit_slope, wg.limit_slope),
      number("ground min_run_m", sg.min_run_m, wg.min_run_m),
      number("ground gradient_run_m", sg.gradient_run_m, wg.gradient_run_m),
      number("ground pseudo_line_bin_deg", sg.pseudo_line_bin_deg, wg.pseudo_line_bin_deg),
      flag("ground use_scan_lines", sg.use_scan_lines, wg.use_scan_lines),
  };
  for (const std::string& d : differences)
    if (!d.empty()) return d;
  return {};
}

std::string modificationTimeUtc(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  std::tm utc{};
  if (!::gmtime_r(&st.st_mtime, &utc)) return {};
  char buffer[32];
  return std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M:%S UTC", &utc) ? std::string(buffer) : std::string();
}

}  // namespace

std::string describeOrigins(const RunOrigins& origins) {
  std::string stored, ran, oldest, newest;
  for (const auto& entry : origins) {
    const RunOrigin& origin = entry.second;
    std::string& list = origin.stored ? stored : ran;
    if (!list.empty()) list += ", ";
    list += origin.variant;
    if (!origin.stored && !origin.reason.empty()) list += " (" + origin.reason + ")";
    if (origin.stored && !origin.written_utc.empty()) {
      if (oldest.empty() || origin.written_utc < oldest) oldest = origin.written_utc;
      if (newest.empty() || origin.written_utc > newest) newest = origin.written_utc;
    }
  }
  std::string line;
  if (!stored.empty()) {
    line = "opened stored results (" + stored + ")";
    if (!oldest.empty()) line += oldest == newest ? " written " + oldest : " written " + oldest + " to " + newest;
  }
  if (!ran.empty()) line += (line.empty() ? "ran " : "; ran ") + ran;
  return line;
}

std::shared_ptr<const PipelineResult> loadStoredRun(const InspectorDocument& document, const PipelineSettings& settings,
                                                    RunOrigin& origin) {
  origin = RunOrigin{};
  origin.variant = runVariantName(settings);
  if (!document.isSession()) {
    origin.reason = "not a session";
    return nullptr;
  }
  origin.directory = runResultsDirectory(document.path, origin.variant);
  const std::string name = "results/" + origin.variant;
  std::error_code ec;
  const fs::path report = origin.directory / "report.json";
  if (!fs::exists(report, ec)) {
    origin.reason = "no " + name;
    return nullptr;
  }
  const fs::path manifest = document.path / kSessionManifestFileName;
  const auto report_time = fs::last_write_time(report, ec);
  const auto manifest_time = ec ? report_time : fs::last_write_time(manifest, ec);
  if (!ec && manifest_time > report_time) {
    origin.reason = name + " is stale: " + std::string(kSessionManifestFileName) + " is newer than its report.json";
    return nullptr;
  }
  Result<PipelineResult> run = readRunResults(origin.directory);
  if (!run) {
    origin.reason = name + " unreadable: " + run.message();
    return nullptr;
  }
  if (const std::string d = settingsDifference(run->settings, settings); !d.empty()) {
    origin.reason = name + " has other settings: " + d;
    return nullptr;
  }
  for (const ScanOutcome& s : run->scans)
    if (s.scan_index < 0 || static_cast<std::size_t>(s.scan_index) >= document.numScans()) {
      origin.reason = name + " lists scan " + std::to_string(s.scan_index) + ", the session has " +
                      std::to_string(document.numScans());
      return nullptr;
    }
  // The run keeps the settings asked for: those report.json does not store (the EKF's, the registration's other
  // knobs) are then the ones a Re-run would use.
  run->settings = settings;
  origin.stored = true;
  origin.written_utc = modificationTimeUtc(report);
  return std::make_shared<const PipelineResult>(std::move(*run));
}

std::variant<OpenedDocument, Refusal> openAndRun(const std::filesystem::path& path, const PipelineSettings& settings,
                                                 const ProgressCallback& progress, bool use_stored) {
  Result<InspectorDocument> doc = openDocument(
      path, settings.ground, [&](double f, std::string_view s) { return reportProgress(progress, 0.5 * f, s); });
  if (!doc) return Refusal{"Cannot open " + path.string(), doc.message()};
  OpenedDocument opened;
  opened.document = std::make_shared<const InspectorDocument>(std::move(*doc));
  if (!opened.document->isSession()) return opened;
  constexpr double kShare = 0.5 / std::size(kInspectorMethods);
  int k = 0;
  for (LocalizationMethod m : kInspectorMethods) {
    PipelineSettings s = settings;
    s.method = m;
    const double base = 0.5 + k++ * kShare;
    const std::string prefix = std::string(toString(m)) + ": ";
    RunOrigin& origin = opened.origins[m];
    if (use_stored) {
      if (!reportProgress(progress, base, prefix + "reading stored results"))
        return Refusal{"Cannot process " + path.string(), "cancelled"};
      if (std::shared_ptr<const PipelineResult> stored = loadStoredRun(*opened.document, s, origin)) {
        opened.runs[m] = std::move(stored);
        continue;
      }
    } else {
      origin.variant = runVariantName(s);
      origin.directory = runResultsDirectory(opened.document->path, origin.variant);
      origin.reason = "stored results not used";
    }
    Result<std::shared_ptr<const PipelineResult>> r =
        runMethod(*opened.document, s, [&](double f, std::string_view step) {
          return reportProgress(progress, base + f * kShare, prefix + std::string(step));
        });
    if (!r) return Refusal{"Cannot process " + path.string(), r.message()};
    opened.runs[m] = *r;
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
  origins_ = std::move(opened.origins);
  merge_.reset();
  showing_interactive_map_ = false;
}

void InspectorModel::setRuns(MethodRuns runs) {
  runs_ = std::move(runs);
  for (auto& entry : origins_) {
    RunOrigin& origin = entry.second;
    origin.stored = false;
    origin.written_utc.clear();
    origin.reason = "re-run";
  }
}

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

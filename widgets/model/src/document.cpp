#include "tilam/inspector/document.h"

#include <system_error>

#include "tilam/io/cloud_readers.h"
#include "tilam/io/session_store.h"

namespace tilam::inspector {

namespace fs = std::filesystem;

Result<InspectorDocument> openDocument(const fs::path& path, const GroundFilterSettings& ground,
                                       const ProgressCallback& progress, GroundMethod method) {
  std::error_code ec;
  InspectorDocument doc;
  doc.path = path;
  if (fs::is_directory(path, ec)) {
    if (!fs::exists(path / kSessionManifestFileName, ec))
      return Error(path.string() + ": not a session directory (no " + std::string(kSessionManifestFileName) + ")");
    Result<Session> session = readSession(path, progress);
    if (!session) return session.error();
    std::size_t points = 0;
    for (const Scan& s : session->scans) points += s.cloud_L.size();
    doc.description = "session " + path.filename().string() + ": " + std::to_string(session->scans.size()) +
                      " scans, " + std::to_string(points) + " points";
    doc.session = std::make_shared<const Session>(std::move(*session));
    return doc;
  }
  if (!fs::exists(path, ec)) return Error(path.string() + ": no such file or directory");
  if (!cloudFormatFromPath(path))
    return Error(path.string() +
                 ": not a session directory, and not a cloud file the readers know "
                 "(.pcd, .ply, .bin, .3d, .csv, .xyz, .txt)");
  if (!reportProgress(progress, 0.0, "reading " + path.filename().string())) return Error("cancelled");
  Result<LoadedCloud> loaded = readPointCloud(path);
  if (!loaded) return loaded.error();
  doc.cloud = std::move(loaded->cloud);
  if (doc.cloud.empty()) return Error(path.string() + ": the file holds no points");
  const bool labelled = doc.cloud.hasLabel();  // a map exported with its `ground` field keeps its classes
  std::string classes = ", classes from the file";
  if (!labelled) {
    if (!reportProgress(progress, 0.6, "separating the ground")) return Error("cancelled");
    GroundSplitSettings split_settings;
    split_settings.method = method;
    split_settings.scan = ground;
    Result<GroundSplit> split = splitGround(doc.cloud, split_settings);
    if (!split) return split.error().withContext(path.string());
    doc.sensor_height_m = split->method == CloudKind::Scan ? split->sensor_height_m : 0.0;
    doc.cloud.label = std::move(split->labels);
    classes = ", ground split on open: " + describe(*split);
  }
  doc.description = path.filename().string() + ": " + std::string(toString(loaded->format)) + ", " +
                    std::to_string(doc.cloud.size()) + " points" + classes;
  return doc;
}

Result<std::shared_ptr<const PipelineResult>> runMethod(const InspectorDocument& document,
                                                        const PipelineSettings& settings,
                                                        const ProgressCallback& progress) {
  if (!document.isSession())
    return Error(document.path.string() + ": a single cloud has no logs to localize with; open a session");
  Result<PipelineResult> run = runPipeline(*document.session, settings, progress);
  if (!run) return run.error().withContext(document.path.string());
  return std::make_shared<const PipelineResult>(std::move(*run));
}

Eigen::Isometry3d scanPose(const InspectorDocument& document, std::size_t index, const PipelineResult* run) {
  if (!document.isSession()) return Eigen::Isometry3d::Identity();
  const Session& session = *document.session;
  if (std::optional<Eigen::Isometry3d> truth = groundTruthScanPose(session, index)) return *truth;
  if (run) {
    for (const ScanOutcome& s : run->scans)
      if (s.scan_index == static_cast<int>(index) && s.used) return s.T_W_B;
    if (auto T = interpolatePose(run->trajectory, session.manifest.scans[index].t_s)) return *T;
  }
  return Eigen::Isometry3d::Identity();
}

Result<PointCloud> classifiedScan(const InspectorDocument& document, std::size_t index,
                                  const GroundFilterSettings& ground, const PipelineResult* run) {
  if (index >= document.numScans())
    return Error(document.path.string() + ": no scan " + std::to_string(index) + " (there are " +
                 std::to_string(document.numScans()) + ")");
  if (!document.isSession()) return document.cloud;
  const Session& session = *document.session;
  const Eigen::Isometry3d T_W_B = scanPose(document, index, run);
  const Eigen::Isometry3d T_W_L = T_W_B * session.manifest.robot.T_B_L;
  PointCloud cloud_W = transformed(session.scans[index].cloud_L, T_W_L);
  Result<std::vector<PointLabel>> labels = classifyGround(cloud_W, T_W_L.translation(), T_W_B.translation(), ground);
  if (!labels) return labels.error().withContext(document.path.string() + " scan " + std::to_string(index));
  cloud_W.label = std::move(*labels);
  return cloud_W;
}

}  // namespace tilam::inspector

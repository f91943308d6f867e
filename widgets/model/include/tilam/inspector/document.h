#pragma once
// What the inspector has open: a session directory or a single cloud file, and the pipeline runs made on it.
// Plain data and pure functions (no Qt): the GUI calls them on a worker thread, the CLI mode directly.

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/ground/ground_split.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/core/session.h"

namespace tilam::inspector {

/// An open session directory, or an open cloud file.
struct InspectorDocument {
  std::filesystem::path path;
  std::shared_ptr<const Session> session;  ///< a session directory; null for a cloud file
  /// A cloud file: its points in the file's frame, intensity when the file has one; label = the classes the
  /// file holds (a PCD `ground` or `true_ground` field), or else the ground split computed when it was opened
  /// (splitGround: the scan method around a sensor at the origin, or the map method for a map).
  PointCloud cloud;
  /// Cloud file: the sensor height the scan method assumed (0: classes from the file, or the map method).
  double sensor_height_m = 0.0;
  std::string description;  ///< one line: what was opened (format, counts, where the classes came from)

  bool isSession() const { return session != nullptr; }
  std::size_t numScans() const { return session ? session->scans.size() : 1; }
};

/// Opens `path`: a directory with session.json, or any cloud file the readers know (PCD, PLY, KITTI .bin,
/// uos .3d, CSV/XYZ/TXT). A cloud file without classes is split with `method` (Auto: detected, as
/// `tilam ground`), the scan method with `ground`; the description says which method ran. Errors name the file
/// and the place in it (a truncated scan, a bad header, ...).
Result<InspectorDocument> openDocument(const std::filesystem::path& path, const GroundFilterSettings& ground = {},
                                       const ProgressCallback& progress = {}, GroundMethod method = GroundMethod::Auto);

/// One pipeline run per method, shared read-only between threads.
using MethodRuns = std::map<LocalizationMethod, std::shared_ptr<const PipelineResult>>;

/// Runs `settings.method` on the document's session. Errors: not a session, the pipeline's errors.
Result<std::shared_ptr<const PipelineResult>> runMethod(const InspectorDocument& document,
                                                        const PipelineSettings& settings,
                                                        const ProgressCallback& progress = {});

/// The base pose of scan `index`: the ground truth when the session has it, otherwise `run`'s pose of the
/// scan (or its trajectory at that time), otherwise identity. Cloud files: identity.
Eigen::Isometry3d scanPose(const InspectorDocument& document, std::size_t index, const PipelineResult* run = nullptr);

/// Scan `index` in the world frame at scanPose(), label = the ground split at that pose (cloud files: the
/// cloud with the split computed on open). Errors: bad index, a scan the ground filter rejects.
Result<PointCloud> classifiedScan(const InspectorDocument& document, std::size_t index,
                                  const GroundFilterSettings& ground = {}, const PipelineResult* run = nullptr);

}  // namespace tilam::inspector

#pragma once
// A session recorded as it is measured (tilam-robot), in the directory layout of session_store.h.
//
// create() writes session.json with no scans and the logs with their headers. Samples are buffered and written
// as whole lines (CsvLogAppender); addScan() first writes the logs' buffered lines, then scans/NNN.pcd
// atomically, then session.json atomically with the new scan listed. So at every moment the directory is a
// valid session: a process killed at any point leaves every scan that was listed complete, and the logs hold
// every sample flushed before (at least those up to the last listed scan). Not thread-safe: one thread records.

#include <cstddef>
#include <filesystem>
#include <memory>

#include "tilam/core/result.h"
#include "tilam/core/session.h"

namespace tilam {

/// What create() writes and may replace.
struct SessionRecorderOptions {
  /// Replace an existing `dir`, but only when it is a session (has session.json) or an empty directory.
  bool overwrite = false;
  bool ground_truth = false;  ///< record ground_truth.csv (a simulated robot)
  bool markers = false;       ///< record markers.csv (a simulated robot)
};

class SessionRecorder {
 public:
  /// Starts a recording in `dir` (missing parents are created). `manifest` describes the robot and sensors; its
  /// scan list must be empty and its log flags are set here. Errors: an existing directory that is not empty
  /// (unless options.overwrite and it is a session), an invalid manifest, the file system's errors, each naming
  /// the path.
  static Result<SessionRecorder> create(const std::filesystem::path& dir, SessionManifest manifest,
                                        const SessionRecorderOptions& options = {});
  SessionRecorder(SessionRecorder&&) noexcept;
  SessionRecorder& operator=(SessionRecorder&&) noexcept;
  ~SessionRecorder();  ///< writes the buffered log lines

  // Samples in time order per log; errors name the file and the sample (a time not after the one before).
  [[nodiscard]] Status addImu(const ImuSample& sample);
  [[nodiscard]] Status addOdometry(const OdometrySample& sample);
  [[nodiscard]] Status addGroundTruth(const StampedPose& pose);  ///< std::logic_error unless options.ground_truth
  [[nodiscard]] Status addMarker(const Marker& marker);          ///< std::logic_error unless options.markers
  /// Adds scan number numScans() taken at t_s for duration_s seconds (see the file comment for the order of the
  /// writes). Errors: a scan that starts before the previous one ends, the PCD encoder's and the file system's.
  [[nodiscard]] Status addScan(const Scan& scan, double t_s, double duration_s);
  /// Writes the buffered log lines (and fdatasync()s them with `sync`).
  [[nodiscard]] Status flush(bool sync = false);

  std::size_t numScans() const;
  const std::filesystem::path& directory() const;
  const SessionManifest& manifest() const;  ///< as written to session.json last

 private:
  struct Impl;
  explicit SessionRecorder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam

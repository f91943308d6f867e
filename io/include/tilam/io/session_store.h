#pragma once
// The session directory (docs/architecture.md §Formats): reading, writing and summarising it.
//
//   session.json      the manifest (format "tilam-session", version kSessionFormatVersion; layout below)
//   scans/NNN.pcd     one binary PCD per scan (pcd.h), NNN = scan index with at least 3 digits
//   imu.csv odom.csv ground_truth.csv markers.csv   the logs (csv_logs.h), each only when it has samples
//
// session.json is an object with exactly these keys (units: metres, radians, seconds, except where a key
// names its unit, e.g. laser.beam_step_deg):
//   format "tilam-session", format_version 1, name,
//   units {"length": "m", "angle": "rad", "time": "s"}             required, exactly these values
//   conventions {"euler": "ZYX yaw-pitch-roll, R_W_B = Rz(yaw) Ry(pitch) Rx(roll)",
//                "pitch": "positive nose down", "frames": "..."}   documentation; euler and pitch checked
//   source {generator, scenario, seed}
//   robot {footprint_length_m, footprint_width_m, T_B_L}           T_B_L: 4x4 row-major [[r00, r01, r02, tx], ...
//                                                                   [0, 0, 0, 1]], maps L coordinates into B
//   laser {model, convention ("paper-equations"|"paper-text"), range_min_m, range_max_m, range_resolution_m,
//          range_noise_m, beam_min_deg, beam_max_deg, beam_step_deg, turntable_min_deg, turntable_max_deg,
//          turntable_step_deg, line_rate_hz}
//   imu {model, rate_hz, attitude_noise_rad, rate_noise_rad_s, rate_bias_rad_s}
//   odometry {model, rate_hz, speed_noise_m_s, slip_fraction}
//   nominal_speed_m_s, planned_path_W [[x, y], ...]
//   logs {"imu": "imu.csv", "odometry": "odom.csv", "ground_truth": "ground_truth.csv", "markers": "markers.csv"}
//        each key present exactly when the log exists (sets SessionManifest::has_imu etc.)
//   scans [{"index": 0, "time_s": ..., "duration_s": ..., "file": "scans/000.pcd", "points": ...}, ...]
// Unknown keys are errors (they are usually typos). Doubles are written in their shortest exact form.
//
// Errors name the file and the place: "s1/session.json:12: robot.footprint_width_m: expected a number,
// found string \"abc\"", "s1/session.json:40:1: syntax error ...", "s1/scans/003.pcd: truncated: ...".
// All functions are thread-safe for different directories; they do not lock a directory against
// concurrent writers.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/core/session.h"

namespace tilam {

/// File names inside a session directory.
inline constexpr std::string_view kSessionManifestFileName = "session.json";
inline constexpr std::string_view kImuLogFileName = "imu.csv";
inline constexpr std::string_view kOdometryLogFileName = "odom.csv";
inline constexpr std::string_view kGroundTruthFileName = "ground_truth.csv";
inline constexpr std::string_view kMarkersFileName = "markers.csv";

/// The file the writer uses for scan `index`, relative to the session directory: "scans/007.pcd".
std::string sessionScanFileName(std::size_t index);

/// Parses the text of a session.json (`source` names it in messages), checks format, version, units and
/// conventions, every type, and finally SessionManifest::validate() (its message prefixed by `source`).
Result<SessionManifest> parseSessionManifest(std::string_view json_text, std::string_view source);

/// The session.json text of `manifest` (keys in the order above, two-space indent, final newline).
/// Errors when manifest.validate() fails. Same manifest, same bytes.
Result<std::string> formatSessionManifest(const SessionManifest& manifest);

/// Reads and parses `dir`/session.json.
Result<SessionManifest> readSessionManifest(const std::filesystem::path& dir);

/// Reads scan `scan_index` of the session (raw convention from manifest.laser) and checks that it has the
/// number of points the manifest lists. Throws std::out_of_range when scan_index >= manifest.scans.size().
Result<Scan> readSessionScan(const std::filesystem::path& dir, const SessionManifest& manifest, std::size_t scan_index);

/// Reads the whole session: manifest, every scan, and the logs the manifest lists. `progress` is called
/// before each file; when it returns false the read stops with Error "cancelled".
Result<Session> readSession(const std::filesystem::path& dir, const ProgressCallback& progress = {});

/// Options of writeSession.
struct SessionWriteOptions {
  /// Replace an existing `dir`, but only when it is a session (has session.json) or an empty directory.
  bool overwrite = false;
};

/// Writes `session` to `dir`. The manifest's scan file names, point counts, indices and log flags are
/// taken from the data (the caller cannot make them inconsistent); session.manifest.scans must have one
/// record per scan (its times are used). Everything is written into a fresh sibling directory
/// "<dir>.tmp-XXXX", which then replaces `dir` (atomically exchanged where the file system supports it,
/// else the old one is moved aside first); so `dir` never holds a half-written session, and on failure or
/// cancellation (Error "cancelled") the temp directory is removed and `dir` is unchanged. An existing
/// `dir` is an error ("<dir> exists; pass overwrite (--force) to replace it") unless options.overwrite.
/// Missing parent directories are created. Same Session, byte-identical directory.
[[nodiscard]] Status writeSession(const std::filesystem::path& dir, const Session& session,
                                  const SessionWriteOptions& options = {}, const ProgressCallback& progress = {});

/// One scan in a SessionSummary (counts read from the file, checked against the manifest).
struct SessionScanSummary {
  int index = 0;
  double t_s = 0.0;
  double duration_s = 0.0;
  std::size_t num_points = 0;
  bool has_raw = false;     ///< the file has range/beam/turntable/line
  bool has_labels = false;  ///< the file has true_ground
};

/// What `tilam info` prints about a session.
struct SessionSummary {
  SessionManifest manifest;
  std::size_t num_scans = 0;
  std::size_t total_points = 0;
  std::vector<SessionScanSummary> scans;
  /// Earliest and latest time of any scan (start to start + duration) or log sample, seconds; both 0 when
  /// the session has neither.
  double start_s = 0.0;
  double end_s = 0.0;
  double duration_s = 0.0;                           ///< end_s - start_s
  double planned_path_length_m = 0.0;                ///< polyline length of manifest.planned_path_W
  std::optional<double> ground_truth_path_length_m;  ///< pathLength(ground truth), when there is one
  std::size_t num_imu_samples = 0;
  std::size_t num_odometry_samples = 0;
  std::size_t num_ground_truth_poses = 0;
  std::size_t num_markers = 0;
};

/// Reads every file of the session fully (one scan in memory at a time), so that a corrupt or truncated
/// file anywhere is reported, naming that file; `progress` as for readSession.
Result<SessionSummary> summarizeSession(const std::filesystem::path& dir, const ProgressCallback& progress = {});

}  // namespace tilam

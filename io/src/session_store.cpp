// Reading, writing and summarising session directories (session_store.h). The JSON mapping of the
// manifest is in session_manifest.cpp.

#include "tilam/io/session_store.h"

#include <fcntl.h>

#include <algorithm>
#include <cerrno>
#include <functional>
#include <stdexcept>
#include <string>
#include <system_error>

#include "file_util.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/csv_logs.h"
#include "tilam/io/pcd.h"

namespace tilam {
namespace fs = std::filesystem;

namespace {

const Error kCancelled("cancelled");

fs::path logPath(const fs::path& dir, std::string_view name) { return dir / std::string(name); }

// Visits the files of a session in order: each scan (handed to `on_scan`, then dropped unless it keeps it)
// and the listed logs, which are stored in `logs`. Progress before each file.
Status readContents(const fs::path& dir, const SessionManifest& manifest, const ProgressCallback& progress,
                    const std::function<void(std::size_t, Scan&&)>& on_scan, Session& logs) {
  const std::size_t num_logs =
      std::size_t{manifest.has_imu} + manifest.has_odometry + manifest.has_ground_truth + manifest.has_markers;
  const double total = static_cast<double>(manifest.scans.size() + num_logs);
  std::size_t done = 0;
  const auto step = [&](const std::string& what) {
    return reportProgress(progress, static_cast<double>(done++) / std::max(total, 1.0), what);
  };

  for (std::size_t i = 0; i < manifest.scans.size(); ++i) {
    if (!step("reading " + manifest.scans[i].file)) return kCancelled;
    auto scan = readSessionScan(dir, manifest, i);
    if (!scan) return scan.error();
    on_scan(i, std::move(scan).value());
  }
  // A listed log: progress, then the log read into its field of `logs`.
  const auto readLog = [&](bool listed, std::string_view file, const auto& read, auto& out) -> Status {
    if (!listed) return Status::ok();
    if (!step("reading " + std::string(file))) return kCancelled;
    auto log = read(logPath(dir, file));
    if (!log) return log.error();
    out = std::move(log).value();
    return Status::ok();
  };
  TILAM_RETURN_IF_ERROR(readLog(manifest.has_imu, kImuLogFileName, readImuCsv, logs.imu));
  TILAM_RETURN_IF_ERROR(readLog(manifest.has_odometry, kOdometryLogFileName, readOdometryCsv, logs.odometry));
  TILAM_RETURN_IF_ERROR(
      readLog(manifest.has_ground_truth, kGroundTruthFileName, readGroundTruthCsv, logs.ground_truth));
  TILAM_RETURN_IF_ERROR(readLog(manifest.has_markers, kMarkersFileName, readMarkersCsv, logs.markers));
  // The work is complete: a "stop" answer to the final report changes nothing.
  (void)reportProgress(progress, 1.0, "done");
  return Status::ok();
}

// Removes a directory tree when it goes out of scope, unless released.
// The manifest as the writer stores it: file names, points, indices and log flags from the data.
Result<SessionManifest> manifestForWriting(const Session& session) {
  if (session.scans.size() != session.manifest.scans.size())
    return Error("the session has " + std::to_string(session.scans.size()) + " scans but its manifest lists " +
                 std::to_string(session.manifest.scans.size()));
  SessionManifest m = session.manifest;
  m.format_version = kSessionFormatVersion;
  for (std::size_t i = 0; i < m.scans.size(); ++i) {
    const Scan& scan = session.scans[i];
    if (!scan.raw.measurements.empty() && scan.raw.convention != m.laser.convention)
      return Error("scans[" + std::to_string(i) + "]: the raw scan uses the " +
                   std::string(toString(scan.raw.convention)) + " convention, the session's laser " +
                   std::string(toString(m.laser.convention)));
    m.scans[i].index = static_cast<int>(i);
    m.scans[i].file = sessionScanFileName(i);
    m.scans[i].num_points = scanPointCount(scan);
  }
  m.has_imu = !session.imu.empty();
  m.has_odometry = !session.odometry.empty();
  m.has_ground_truth = !session.ground_truth.empty();
  m.has_markers = !session.markers.empty();
  return m;
}

}  // namespace

Result<SessionManifest> readSessionManifest(const fs::path& dir) {
  const fs::path path = dir / std::string(kSessionManifestFileName);
  auto text = readWholeFile(path);
  if (!text) return text.error();
  return parseSessionManifest(*text, path.string());
}

Result<Scan> readSessionScan(const fs::path& dir, const SessionManifest& manifest, std::size_t scan_index) {
  if (scan_index >= manifest.scans.size())
    throw std::out_of_range("readSessionScan: scan " + std::to_string(scan_index) + " of " +
                            std::to_string(manifest.scans.size()));
  const ScanRecord& record = manifest.scans[scan_index];
  const fs::path path = dir / record.file;
  auto scan = readScanPcd(path, manifest.laser.convention);
  if (!scan) return scan.error();
  if (scan->cloud_L.size() != record.num_points)
    return Error(path.string() + ": has " + std::to_string(scan->cloud_L.size()) + " points, " +
                 std::string(kSessionManifestFileName) + " lists " + std::to_string(record.num_points) + " (scans[" +
                 std::to_string(scan_index) + "].points)");
  return scan;
}

Result<Session> readSession(const fs::path& dir, const ProgressCallback& progress) {
  auto manifest = readSessionManifest(dir);
  if (!manifest) return manifest.error();
  Session session;
  session.scans.resize(manifest->scans.size());
  TILAM_RETURN_IF_ERROR(readContents(
      dir, *manifest, progress, [&](std::size_t i, Scan&& scan) { session.scans[i] = std::move(scan); }, session));
  session.manifest = std::move(manifest).value();
  return session;
}

Status writeSession(const fs::path& dir_in, const Session& session, const SessionWriteOptions& options,
                    const ProgressCallback& progress) {
  const fs::path dir = dir_in.has_filename() ? dir_in : dir_in.parent_path();  // "out/s1/" -> "out/s1"
  if (dir.empty()) throw std::invalid_argument("writeSession: empty directory name");
  const std::string name = dir.string();

  auto manifest = manifestForWriting(session);
  if (!manifest) return manifest.error().withContext(name);
  auto manifest_text = formatSessionManifest(*manifest);
  if (!manifest_text) return manifest_text.error().withContext(name);

  std::error_code ec;
  const fs::file_status status = fs::symlink_status(dir, ec);
  const bool exists = fs::exists(status);
  if (exists) {
    if (!options.overwrite) return Error(name + " exists; pass overwrite (--force) to replace it");
    const bool is_session = fs::is_directory(status) && fs::exists(dir / std::string(kSessionManifestFileName), ec);
    const bool is_empty_dir = fs::is_directory(status) && fs::is_empty(dir, ec);
    if (!is_session && !is_empty_dir)
      return Error(name + " exists and is neither a session (no " + std::string(kSessionManifestFileName) +
                   ") nor an empty directory; refusing to replace it");
  } else if (dir.has_parent_path()) {
    fs::create_directories(dir.parent_path(), ec);
    if (ec) return Error(name + ": cannot create the parent directory: " + ec.message());
  }

  auto temp = io_detail::createUniqueDirectory(name + ".tmp-");
  if (!temp) return temp.error().withContext(name);
  io_detail::TreeRemover remove_temp(*temp);

  const std::size_t num_logs =
      std::size_t{manifest->has_imu} + manifest->has_odometry + manifest->has_ground_truth + manifest->has_markers;
  const double total = static_cast<double>(session.scans.size() + num_logs + 1);
  std::size_t done = 0;
  const auto step = [&](const std::string& what) {
    return reportProgress(progress, static_cast<double>(done++) / total, what);
  };

  fs::create_directory(*temp / "scans", ec);
  if (ec) return Error(name + ": cannot create " + (*temp / "scans").string() + ": " + ec.message());
  for (std::size_t i = 0; i < session.scans.size(); ++i) {
    const std::string& file = manifest->scans[i].file;
    if (!step("writing " + file)) return kCancelled;
    auto bytes = encodeScanPcd(session.scans[i]);
    if (!bytes) return bytes.error().withContext(name + ": scans[" + std::to_string(i) + "]");
    TILAM_RETURN_IF_ERROR(writeFileAtomically(*temp / file, *bytes));
  }
  const auto writeLog = [&](bool present, std::string_view file, const auto& write) -> Status {
    if (!present) return Status::ok();
    if (!step("writing " + std::string(file))) return kCancelled;
    if (auto s = write(logPath(*temp, file)); !s) return s.error().withContext(name);
    return Status::ok();
  };
  TILAM_RETURN_IF_ERROR(
      writeLog(manifest->has_imu, kImuLogFileName, [&](const fs::path& p) { return writeImuCsv(p, session.imu); }));
  TILAM_RETURN_IF_ERROR(writeLog(manifest->has_odometry, kOdometryLogFileName,
                                 [&](const fs::path& p) { return writeOdometryCsv(p, session.odometry); }));
  TILAM_RETURN_IF_ERROR(writeLog(manifest->has_ground_truth, kGroundTruthFileName,
                                 [&](const fs::path& p) { return writeGroundTruthCsv(p, session.ground_truth); }));
  TILAM_RETURN_IF_ERROR(writeLog(manifest->has_markers, kMarkersFileName,
                                 [&](const fs::path& p) { return writeMarkersCsv(p, session.markers); }));
  if (!step("writing session.json")) return kCancelled;
  TILAM_RETURN_IF_ERROR(writeFileAtomically(*temp / std::string(kSessionManifestFileName), *manifest_text));

  TILAM_RETURN_IF_ERROR(io_detail::installDirectory(*temp, dir, exists));
  remove_temp.release();
  (void)reportProgress(progress, 1.0, "done");
  return Status::ok();
}

Result<SessionSummary> summarizeSession(const fs::path& dir, const ProgressCallback& progress) {
  auto manifest = readSessionManifest(dir);
  if (!manifest) return manifest.error();
  SessionSummary summary;
  summary.num_scans = manifest->scans.size();
  Session logs;
  TILAM_RETURN_IF_ERROR(readContents(
      dir, *manifest, progress,
      [&](std::size_t i, Scan&& scan) {
        const ScanRecord& record = manifest->scans[i];
        summary.scans.push_back(SessionScanSummary{record.index, record.t_s, record.duration_s, scan.cloud_L.size(),
                                                   !scan.raw.measurements.empty(), scan.cloud_L.hasLabel()});
        summary.total_points += scan.cloud_L.size();
      },
      logs));

  bool have_time = false;
  const auto cover = [&](double t0, double t1) {
    summary.start_s = have_time ? std::min(summary.start_s, t0) : t0;
    summary.end_s = have_time ? std::max(summary.end_s, t1) : t1;
    have_time = true;
  };
  for (const ScanRecord& s : manifest->scans) cover(s.t_s, s.t_s + s.duration_s);
  if (!logs.imu.empty()) cover(logs.imu.front().t_s, logs.imu.back().t_s);
  if (!logs.odometry.empty()) cover(logs.odometry.front().t_s, logs.odometry.back().t_s);
  if (!logs.ground_truth.empty()) cover(logs.ground_truth.front().t_s, logs.ground_truth.back().t_s);
  if (!logs.markers.empty()) cover(logs.markers.front().t_s, logs.markers.back().t_s);
  summary.duration_s = summary.end_s - summary.start_s;

  for (std::size_t i = 1; i < manifest->planned_path_W.size(); ++i)
    summary.planned_path_length_m += (manifest->planned_path_W[i] - manifest->planned_path_W[i - 1]).norm();
  if (manifest->has_ground_truth) summary.ground_truth_path_length_m = pathLength(logs.ground_truth);
  summary.num_imu_samples = logs.imu.size();
  summary.num_odometry_samples = logs.odometry.size();
  summary.num_ground_truth_poses = logs.ground_truth.size();
  summary.num_markers = logs.markers.size();
  summary.manifest = std::move(manifest).value();
  return summary;
}

}  // namespace tilam

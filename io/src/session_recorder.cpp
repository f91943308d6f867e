#include "tilam/io/session_recorder.h"

#include <unistd.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "file_util.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/csv_logs.h"
#include "tilam/io/pcd.h"
#include "tilam/io/session_store.h"

namespace tilam {

namespace fs = std::filesystem;

struct SessionRecorder::Impl {
  fs::path dir;
  SessionManifest manifest;
  std::optional<CsvLogAppender> imu, odometry, ground_truth, markers;

  Status writeManifest() {
    Result<std::string> text = formatSessionManifest(manifest);
    if (!text) return text.error().withContext((dir / kSessionManifestFileName).string());
    return writeFileAtomically(dir / kSessionManifestFileName, *text);
  }

  Status flush(bool sync) {
    for (std::optional<CsvLogAppender>* log : {&imu, &odometry, &ground_truth, &markers}) {
      if (*log) TILAM_RETURN_IF_ERROR((*log)->flush(sync));
    }
    return Status::ok();
  }
};

Result<SessionRecorder> SessionRecorder::create(const fs::path& dir, SessionManifest manifest,
                                                const SessionRecorderOptions& options) {
  if (dir.empty()) throw std::invalid_argument("SessionRecorder: empty directory name");
  if (!manifest.scans.empty()) throw std::invalid_argument("SessionRecorder: the manifest must list no scans");
  const std::string name = dir.string();
  std::error_code ec;
  std::optional<fs::path> old;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) return Error(name + " exists and is not a directory");
    if (!fs::is_empty(dir, ec)) {
      if (!options.overwrite) return Error(name + " exists; pass overwrite (--force) to replace it");
      if (!fs::exists(dir / kSessionManifestFileName, ec))
        return Error(name + " exists and is not a session (no session.json); it is left as it is");
    }
    old = dir;
  }
  // The start of the recording (the manifest and the logs' headers) is made in a sibling directory and put in
  // place by one rename (or an atomic exchange with the old session): a process killed at any moment leaves
  // `dir` absent (when there was none), the old session, or a valid new one (and at worst one stale sibling),
  // never a half-made directory.
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) return Error(parent.string() + ": cannot create the directory: " + ec.message());
  // Siblings a killed recorder left behind (one recorder per directory at a time).
  const std::string stem = dir.filename().string();
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string sibling = entry.path().filename().string();
    if (sibling.rfind(stem + ".tmp-", 0) == 0 || sibling.rfind(stem + ".old-", 0) == 0)
      fs::remove_all(entry.path(), ec);
  }
  const std::string suffix = std::to_string(::getpid());
  fs::path temp = dir;
  temp += ".tmp-" + suffix;
  fs::remove_all(temp, ec);
  fs::create_directory(temp, ec);
  if (ec) return Error(temp.string() + ": cannot create the directory: " + ec.message());

  auto impl = std::make_unique<Impl>();
  manifest.has_imu = true;
  manifest.has_odometry = true;
  manifest.has_ground_truth = options.ground_truth;
  manifest.has_markers = options.markers;
  impl->manifest = std::move(manifest);
  using Log = CsvLogAppender::Log;
  struct LogFile {
    std::optional<CsvLogAppender>* slot;
    std::string_view file;
    Log log;
  };
  std::vector<LogFile> logs = {{&impl->imu, kImuLogFileName, Log::Imu},
                               {&impl->odometry, kOdometryLogFileName, Log::Odometry}};
  if (options.ground_truth) logs.push_back({&impl->ground_truth, kGroundTruthFileName, Log::GroundTruth});
  if (options.markers) logs.push_back({&impl->markers, kMarkersFileName, Log::Markers});
  const auto made = [&]() -> Status {
    impl->dir = temp;
    TILAM_RETURN_IF_ERROR(impl->writeManifest());
    for (const LogFile& l : logs) {
      Result<CsvLogAppender> header = CsvLogAppender::create(temp / l.file, l.log);
      if (!header) return header.error();
      TILAM_RETURN_IF_ERROR(header->flush(true));
    }
    return Status::ok();
  }();
  if (!made) {
    fs::remove_all(temp, ec);
    return made.error();
  }
  // The old session is exchanged for the new one in one step (installDirectory), so that a kill at any moment
  // leaves the old or the new session at `dir`, and at most one sibling beside it.
  if (Status installed = io_detail::installDirectory(temp, dir, old.has_value()); !installed) {
    fs::remove_all(temp, ec);
    return installed.error().withContext(name + ": cannot put the new session in place");
  }
  impl->dir = dir;
  for (const LogFile& l : logs) {
    Result<CsvLogAppender> appender = CsvLogAppender::openHeaderOnly(dir / l.file, l.log);
    if (!appender) return appender.error();
    l.slot->emplace(std::move(appender).value());
  }
  return SessionRecorder(std::move(impl));
}

SessionRecorder::SessionRecorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SessionRecorder::SessionRecorder(SessionRecorder&&) noexcept = default;
SessionRecorder& SessionRecorder::operator=(SessionRecorder&&) noexcept = default;
SessionRecorder::~SessionRecorder() = default;

Status SessionRecorder::addImu(const ImuSample& sample) { return impl_->imu->append(sample); }
Status SessionRecorder::addOdometry(const OdometrySample& sample) { return impl_->odometry->append(sample); }

Status SessionRecorder::addGroundTruth(const StampedPose& pose) {
  if (!impl_->ground_truth) throw std::logic_error("SessionRecorder: ground truth was not requested at create()");
  return impl_->ground_truth->append(pose);
}

Status SessionRecorder::addMarker(const Marker& marker) {
  if (!impl_->markers) throw std::logic_error("SessionRecorder: markers were not requested at create()");
  return impl_->markers->append(marker);
}

Status SessionRecorder::addScan(const Scan& scan, double t_s, double duration_s) {
  Impl& m = *impl_;
  const std::size_t index = m.manifest.scans.size();
  ScanRecord record;
  record.index = static_cast<int>(index);
  record.t_s = t_s;
  record.duration_s = duration_s;
  record.file = sessionScanFileName(index);
  record.num_points = scanPointCount(scan);
  const std::string where = (m.dir / record.file).string();
  if (!m.manifest.scans.empty()) {
    const ScanRecord& last = m.manifest.scans.back();
    if (!(t_s >= last.t_s + last.duration_s))
      return Error(where + ": the scan starts at t = " + std::to_string(t_s) + " s, before the previous one ends");
  }
  // The logs first: once the scan is listed, the samples up to it are on disk.
  TILAM_RETURN_IF_ERROR(m.flush(false));
  std::error_code ec;
  fs::create_directories(m.dir / "scans", ec);
  if (ec) return Error((m.dir / "scans").string() + ": cannot create the directory: " + ec.message());
  Result<std::string> bytes = encodeScanPcd(scan);
  if (!bytes) return bytes.error().withContext(where);
  TILAM_RETURN_IF_ERROR(writeFileAtomically(m.dir / record.file, *bytes));
  m.manifest.scans.push_back(record);
  if (Status s = m.writeManifest(); !s) {
    m.manifest.scans.pop_back();
    return s;
  }
  return Status::ok();
}

Status SessionRecorder::flush(bool sync) { return impl_->flush(sync); }
std::size_t SessionRecorder::numScans() const { return impl_->manifest.scans.size(); }
const fs::path& SessionRecorder::directory() const { return impl_->dir; }
const SessionManifest& SessionRecorder::manifest() const { return impl_->manifest; }

}  // namespace tilam

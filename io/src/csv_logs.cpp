#include "tilam/io/csv_logs.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "text.h"
#include "tilam/core/rotation.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

using io_detail::at;

// One table: a fixed list of columns, the first one the strictly increasing time `t`. Values are kept
// row-major in one vector: row r, column c is values[r * columns.size() + c].
struct CsvTable {
  std::vector<std::string_view> columns;
  std::vector<double> values;
  std::size_t rows() const { return values.size() / columns.size(); }
  const double* row(std::size_t r) const { return values.data() + r * columns.size(); }
};

std::string headerLine(const std::vector<std::string_view>& columns) {
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c > 0) line += ',';
    line += columns[c];
  }
  return line;
}

// The whole file, checked: header, column counts, numbers, finiteness, time order.
Result<CsvTable> readCsvTable(const std::filesystem::path& path, std::vector<std::string_view> columns) {
  auto text = readWholeFile(path);
  if (!text) return text.error();
  const std::string source = path.string();
  const std::string header = headerLine(columns);
  CsvTable table{std::move(columns), {}};
  const std::size_t width = table.columns.size();

  io_detail::LineReader reader(*text);
  std::string_view line;
  if (!reader.next(line)) return Error(source + ":1: empty file, expected the header '" + header + "'");
  if (line != header)
    return Error(at(source, 1) + "expected the header '" + header + "', found " + io_detail::quoted(line, 80));

  // A log cut off by a kill in the middle of a write (CsvLogAppender: the kernel may stop a write(2) at a page
  // boundary) ends in a line with no line end. That line is dropped when it is not a whole row; one that parses is
  // kept, as in a hand-made file without the last line end.
  const std::size_t last_newline = text->rfind('\n');
  const char* torn_tail = !text->empty() && text->back() != '\n' && last_newline != std::string::npos
                              ? text->data() + last_newline + 1
                              : nullptr;
  double previous_t = 0.0;
  std::size_t previous_line = 0;
  std::vector<double> row(width);
  const auto parseRow = [&](std::string_view line, std::size_t n) -> Status {
    const std::size_t found = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    if (found != width)
      return Error(at(source, n) + "expected " + std::to_string(width) + " comma-separated values (" + header +
                   "), found " + std::to_string(found));
    std::size_t start = 0;
    for (std::size_t column = 0; column < width; ++column) {
      const std::size_t comma = column + 1 < width ? line.find(',', start) : line.size();
      const std::string_view field = line.substr(start, comma - start);
      start = comma + 1;
      const auto value = io_detail::parseDouble(field);
      if (!value || !std::isfinite(*value))
        return Error(at(source, n) + "column '" + std::string(table.columns[column]) + "': expected a " +
                     (value ? "finite " : "") + "number, found " + io_detail::quoted(field));
      row[column] = *value;
    }
    const double t = row[0];
    if (previous_line != 0 && !(t > previous_t)) {
      std::string a, b;
      io_detail::appendDouble(a, t);
      io_detail::appendDouble(b, previous_t);
      return Error(at(source, n) + "t " + a + " is not after t " + b + " on line " + std::to_string(previous_line) +
                   "; times must increase strictly");
    }
    return Status::ok();
  };
  while (reader.next(line)) {
    const std::size_t n = reader.lineNumber();
    if (line.empty()) {
      // Only the end of the file may be blank.
      std::string_view rest;
      bool only_blank = true;
      while (only_blank && reader.next(rest)) only_blank = rest.empty();
      if (only_blank) break;
      return Error(at(source, n) + "empty line; expected " + std::to_string(width) + " values (" + header + ")");
    }
    if (Status parsed = parseRow(line, n); !parsed) {
      if (line.data() == torn_tail) break;  // the torn last write of a killed recorder
      return parsed.error();
    }
    table.values.insert(table.values.end(), row.begin(), row.end());
    previous_t = row[0];
    previous_line = n;
  }
  return table;
}

// The file for a table, after the checks the reader makes (so the writer never writes what it cannot read).
Status writeCsvTable(const std::filesystem::path& path, const CsvTable& table) {
  const std::size_t width = table.columns.size();
  std::string out = headerLine(table.columns);
  out += '\n';
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const double* row = table.row(r);
    for (std::size_t c = 0; c < width; ++c) {
      if (!std::isfinite(row[c]))
        return Error(path.string() + ": sample " + std::to_string(r) + ": " + std::string(table.columns[c]) +
                     " is not finite");
      if (c > 0) out += ',';
      io_detail::appendDouble(out, row[c]);
    }
    if (r > 0 && !(row[0] > table.row(r - 1)[0])) {
      std::string a, b;
      io_detail::appendDouble(a, row[0]);
      io_detail::appendDouble(b, table.row(r - 1)[0]);
      return Error(path.string() + ": sample " + std::to_string(r) + ": t " + a + " is not after t " + b +
                   " of the sample before; times must increase strictly");
    }
    out += '\n';
  }
  return writeFileAtomically(path, out);
}

const std::vector<std::string_view> kImuColumns = {"t", "roll", "pitch", "yaw", "wx", "wy", "wz"};
const std::vector<std::string_view> kOdometryColumns = {"t", "v"};
const std::vector<std::string_view> kGroundTruthColumns = {"t", "x", "y", "z", "yaw", "pitch", "roll"};
const std::vector<std::string_view> kMarkerColumns = {"t", "x", "y", "z"};

}  // namespace

Result<std::vector<ImuSample>> readImuCsv(const std::filesystem::path& path) {
  auto table = readCsvTable(path, kImuColumns);
  if (!table) return table.error();
  std::vector<ImuSample> samples(table->rows());
  for (std::size_t r = 0; r < samples.size(); ++r) {
    const double* v = table->row(r);
    samples[r].t_s = v[0];
    samples[r].attitude = EulerZYX{v[3], v[2], v[1]};
    samples[r].rate_B_rad_s = Eigen::Vector3d(v[4], v[5], v[6]);
  }
  return samples;
}

Status writeImuCsv(const std::filesystem::path& path, const std::vector<ImuSample>& samples) {
  CsvTable table{kImuColumns, {}};
  table.values.reserve(samples.size() * table.columns.size());
  for (const ImuSample& s : samples)
    table.values.insert(table.values.end(), {s.t_s, s.attitude.roll_rad, s.attitude.pitch_rad, s.attitude.yaw_rad,
                                             s.rate_B_rad_s.x(), s.rate_B_rad_s.y(), s.rate_B_rad_s.z()});
  return writeCsvTable(path, table);
}

Result<std::vector<OdometrySample>> readOdometryCsv(const std::filesystem::path& path) {
  auto table = readCsvTable(path, kOdometryColumns);
  if (!table) return table.error();
  std::vector<OdometrySample> samples(table->rows());
  for (std::size_t r = 0; r < samples.size(); ++r) samples[r] = OdometrySample{table->row(r)[0], table->row(r)[1]};
  return samples;
}

Status writeOdometryCsv(const std::filesystem::path& path, const std::vector<OdometrySample>& samples) {
  CsvTable table{kOdometryColumns, {}};
  table.values.reserve(samples.size() * table.columns.size());
  for (const OdometrySample& s : samples) table.values.insert(table.values.end(), {s.t_s, s.speed_m_s});
  return writeCsvTable(path, table);
}

Result<Trajectory> readGroundTruthCsv(const std::filesystem::path& path) {
  auto table = readCsvTable(path, kGroundTruthColumns);
  if (!table) return table.error();
  Trajectory trajectory(table->rows());
  for (std::size_t r = 0; r < trajectory.size(); ++r) {
    const double* v = table->row(r);
    trajectory[r].t_s = v[0];
    trajectory[r].T_W_B = makeTransform(Eigen::Vector3d(v[1], v[2], v[3]), EulerZYX{v[4], v[5], v[6]});
  }
  return trajectory;
}

Status writeGroundTruthCsv(const std::filesystem::path& path, const Trajectory& trajectory) {
  CsvTable table{kGroundTruthColumns, {}};
  table.values.reserve(trajectory.size() * table.columns.size());
  for (const StampedPose& pose : trajectory) {
    const Eigen::Vector3d p = pose.T_W_B.translation();
    const EulerZYX e = eulerFromRotation(pose.T_W_B.linear());
    table.values.insert(table.values.end(), {pose.t_s, p.x(), p.y(), p.z(), e.yaw_rad, e.pitch_rad, e.roll_rad});
  }
  return writeCsvTable(path, table);
}

Result<std::vector<Marker>> readMarkersCsv(const std::filesystem::path& path) {
  auto table = readCsvTable(path, kMarkerColumns);
  if (!table) return table.error();
  std::vector<Marker> markers(table->rows());
  for (std::size_t r = 0; r < markers.size(); ++r) {
    const double* v = table->row(r);
    markers[r] = Marker{v[0], Eigen::Vector3d(v[1], v[2], v[3])};
  }
  return markers;
}

Status writeMarkersCsv(const std::filesystem::path& path, const std::vector<Marker>& markers) {
  CsvTable table{kMarkerColumns, {}};
  table.values.reserve(markers.size() * table.columns.size());
  for (const Marker& m : markers)
    table.values.insert(table.values.end(), {m.t_s, m.position_W.x(), m.position_W.y(), m.position_W.z()});
  return writeCsvTable(path, table);
}

namespace {

const std::vector<std::string_view>& columnsOf(CsvLogAppender::Log log) {
  switch (log) {
    case CsvLogAppender::Log::Imu:
      return kImuColumns;
    case CsvLogAppender::Log::Odometry:
      return kOdometryColumns;
    case CsvLogAppender::Log::GroundTruth:
      return kGroundTruthColumns;
    case CsvLogAppender::Log::Markers:
      break;
  }
  return kMarkerColumns;
}

// Writes all of `bytes`, going on after short writes and EINTR.
Status writeAll(int fd, std::string_view bytes, const std::filesystem::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Error(path.string() + ": cannot write: " + std::strerror(errno));
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return Status::ok();
}

}  // namespace

Result<CsvLogAppender> CsvLogAppender::create(const std::filesystem::path& path, Log log) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0666);
  if (fd < 0) return Error(path.string() + ": cannot create: " + std::strerror(errno));
  CsvLogAppender appender(fd, path, log);
  TILAM_RETURN_IF_ERROR(writeAll(fd, headerLine(columnsOf(log)) + "\n", path));
  return appender;
}

Result<CsvLogAppender> CsvLogAppender::openHeaderOnly(const std::filesystem::path& path, Log log) {
  Result<std::string> text = readWholeFile(path);
  if (!text) return text.error();
  if (*text != headerLine(columnsOf(log)) + "\n")
    return Error(path.string() + ": expected a log holding only the header '" + headerLine(columnsOf(log)) + "'");
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) return Error(path.string() + ": cannot open: " + std::strerror(errno));
  return CsvLogAppender(fd, path, log);
}

CsvLogAppender::CsvLogAppender(CsvLogAppender&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      log_(other.log_),
      buffer_(std::move(other.buffer_)),
      rows_(other.rows_),
      last_t_s_(other.last_t_s_) {}

CsvLogAppender& CsvLogAppender::operator=(CsvLogAppender&& other) noexcept {
  if (this == &other) return *this;
  if (fd_ >= 0) {
    (void)flush();
    ::close(fd_);
  }
  fd_ = std::exchange(other.fd_, -1);
  path_ = std::move(other.path_);
  log_ = other.log_;
  buffer_ = std::move(other.buffer_);
  rows_ = other.rows_;
  last_t_s_ = other.last_t_s_;
  return *this;
}

CsvLogAppender::~CsvLogAppender() {
  if (fd_ < 0) return;
  (void)flush();
  ::close(fd_);
}

Status CsvLogAppender::appendRow(Log log, std::initializer_list<double> values) {
  if (log != log_) throw std::logic_error("CsvLogAppender: a sample of another log");
  if (fd_ < 0) throw std::logic_error("CsvLogAppender: used after a move");
  const std::vector<std::string_view>& columns = columnsOf(log_);
  const double t = *values.begin();
  std::size_t c = 0;
  for (double v : values) {
    if (!std::isfinite(v))
      return Error(path_.string() + ": sample " + std::to_string(rows_) + ": " + std::string(columns[c]) +
                   " is not finite");
    ++c;
  }
  if (rows_ > 0 && !(t > last_t_s_)) {
    std::string a, b;
    io_detail::appendDouble(a, t);
    io_detail::appendDouble(b, last_t_s_);
    return Error(path_.string() + ": sample " + std::to_string(rows_) + ": t " + a + " is not after t " + b +
                 " of the sample before; times must increase strictly");
  }
  c = 0;
  for (double v : values) {
    if (c++ > 0) buffer_ += ',';
    io_detail::appendDouble(buffer_, v);
  }
  buffer_ += '\n';
  last_t_s_ = t;
  ++rows_;
  return Status::ok();
}

Status CsvLogAppender::append(const ImuSample& s) {
  return appendRow(Log::Imu, {s.t_s, s.attitude.roll_rad, s.attitude.pitch_rad, s.attitude.yaw_rad, s.rate_B_rad_s.x(),
                              s.rate_B_rad_s.y(), s.rate_B_rad_s.z()});
}

Status CsvLogAppender::append(const OdometrySample& s) { return appendRow(Log::Odometry, {s.t_s, s.speed_m_s}); }

Status CsvLogAppender::append(const StampedPose& s) {
  const Eigen::Vector3d& t = s.T_W_B.translation();
  const EulerZYX e = eulerFromRotation(s.T_W_B.linear());
  return appendRow(Log::GroundTruth, {s.t_s, t.x(), t.y(), t.z(), e.yaw_rad, e.pitch_rad, e.roll_rad});
}

Status CsvLogAppender::append(const Marker& m) {
  return appendRow(Log::Markers, {m.t_s, m.position_W.x(), m.position_W.y(), m.position_W.z()});
}

Status CsvLogAppender::flush(bool sync) {
  if (fd_ < 0) throw std::logic_error("CsvLogAppender: used after a move");
  if (!buffer_.empty()) {
    TILAM_RETURN_IF_ERROR(writeAll(fd_, buffer_, path_));
    buffer_.clear();
  }
  if (sync && ::fdatasync(fd_) != 0) return Error(path_.string() + ": cannot sync: " + std::strerror(errno));
  return Status::ok();
}

}  // namespace tilam

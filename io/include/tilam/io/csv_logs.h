#pragma once
// The CSV logs of a session (docs/architecture.md §Formats): imu.csv, odom.csv, ground_truth.csv, markers.csv.
//
// Format: one header line with exactly the column names below, then one comma-separated row per sample;
// '\n' line ends ("\r\n" is read too), no quoting, no spaces, no comments. Every field must be a whole
// finite decimal number (NaN and Inf are errors); the first column `t` (seconds on the session clock) must
// increase strictly. Errors name "file:line:" and what was expected, e.g.
// "imu.csv:12: column 'yaw': expected a number, found 'abc'" or
// "odom.csv:7: t 1.5 is not after t 1.6 on line 6; times must increase strictly".
// Writers print each double in the shortest form that reads back exactly (std::to_chars), so write -> read
// is lossless and the same samples always give the same bytes; they refuse data the reader would reject.
// Angles are radians, rates rad/s, lengths metres, speeds m/s. All functions are thread-safe.

#include <filesystem>
#include <string>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/core/samples.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// imu.csv: `t,roll,pitch,yaw,wx,wy,wz` (attitude in the convention of rotation.h; body rates).
Result<std::vector<ImuSample>> readImuCsv(const std::filesystem::path& path);
/// Writes imu.csv atomically.
[[nodiscard]] Status writeImuCsv(const std::filesystem::path& path, const std::vector<ImuSample>& samples);

/// odom.csv: `t,v` (forward speed of the base along x_B).
Result<std::vector<OdometrySample>> readOdometryCsv(const std::filesystem::path& path);
/// Writes odom.csv atomically.
[[nodiscard]] Status writeOdometryCsv(const std::filesystem::path& path, const std::vector<OdometrySample>& samples);

/// ground_truth.csv: `t,x,y,z,yaw,pitch,roll`: T_W_B = makeTransform((x, y, z), (yaw, pitch, roll)).
Result<Trajectory> readGroundTruthCsv(const std::filesystem::path& path);
/// Writes ground_truth.csv atomically; the angles are eulerFromRotation(T_W_B.linear()), so the rotation
/// reads back to within rounding (about 1e-16), the translation and times exactly.
[[nodiscard]] Status writeGroundTruthCsv(const std::filesystem::path& path, const Trajectory& trajectory);

/// markers.csv: `t,x,y,z` (marker position of the base in the world frame).
Result<std::vector<Marker>> readMarkersCsv(const std::filesystem::path& path);
/// Writes markers.csv atomically.
[[nodiscard]] Status writeMarkersCsv(const std::filesystem::path& path, const std::vector<Marker>& markers);

/// One of the four logs, written as its samples arrive (SessionRecorder). create() truncates the file to its
/// header line; each flush() appends the buffered rows of whole lines with write(2). A process killed at any
/// moment leaves a file the readers above accept, with every row flushed before: the kernel may stop a write at
/// a page boundary, which leaves a last line cut short and without its line end, and the readers drop such a line
/// when it is not a whole row (an unterminated last line that parses is kept, as in a hand-made file). It refuses what
/// the reader would reject (a non-finite value, a time not after the one before), naming the file and the sample.
/// Move-only; not thread-safe.
class CsvLogAppender {
 public:
  enum class Log { Imu, Odometry, GroundTruth, Markers };
  static Result<CsvLogAppender> create(const std::filesystem::path& path, Log log);
  /// Appends to an existing log that holds only its header (as create() leaves it). Errors: the file is missing,
  /// or holds anything else.
  static Result<CsvLogAppender> openHeaderOnly(const std::filesystem::path& path, Log log);
  CsvLogAppender(CsvLogAppender&& other) noexcept;
  CsvLogAppender& operator=(CsvLogAppender&& other) noexcept;
  CsvLogAppender(const CsvLogAppender&) = delete;
  CsvLogAppender& operator=(const CsvLogAppender&) = delete;
  ~CsvLogAppender();  ///< flushes what is buffered (errors are lost: call flush() to see them)

  // Each takes the sample type of its log (std::logic_error for another log).
  [[nodiscard]] Status append(const ImuSample& sample);
  [[nodiscard]] Status append(const OdometrySample& sample);
  [[nodiscard]] Status append(const StampedPose& sample);  ///< ground truth
  [[nodiscard]] Status append(const Marker& marker);
  /// Writes the buffered rows; with `sync`, fdatasync()s the file as well.
  [[nodiscard]] Status flush(bool sync = false);
  std::size_t rows() const { return rows_; }  ///< appended so far (flushed or not)

 private:
  CsvLogAppender(int fd, std::filesystem::path path, Log log) : fd_(fd), path_(std::move(path)), log_(log) {}
  Status appendRow(Log log, std::initializer_list<double> values);
  int fd_ = -1;
  std::filesystem::path path_;
  Log log_ = Log::Imu;
  std::string buffer_;
  std::size_t rows_ = 0;
  double last_t_s_ = 0.0;
};

}  // namespace tilam

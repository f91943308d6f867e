#pragma once
// What `tilam process` writes: SESSION/results/<variant>/ with
//
//   trajectory.tum     the EKF pose at every IMU tick (session clock, the one ground_truth.csv uses); smoothed
//                      for a --smooth run, whose filter_trajectory.tum is then the filter's own
//   map.pcd            the global map in W, deduplicated: x y z intensity, line = scan index, ground = the
//                      pipeline's ground split (1 ground, 0 non-ground)
//   terrain/NNN.json   each terrain model the run built, from scan NNN (surface: also NNN.png, the 16-bit
//                      height map, and NNN-slope.png; see terrain_store.h)
//   report.json        Tables 1-3, ATE/RPE, the settings that shape the run, per-scan outcomes (poses before and
//                      after ICP, the registration with its information matrix), the intervals and the terrain
//                      models' list (format "tilam-report", version 2; version 1 lacked the poses, the full
//                      registration and the terrain list, so a run written by it cannot be read back)
//   report.md          the same as Markdown
//
// The directory is written next to its final place and swapped in whole (like a session), so a reader never
// sees a half-written result, and a failed write leaves the previous results untouched.

#include <filesystem>
#include <optional>
#include <string>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/core/result.h"

namespace tilam {

/// The format version of report.json written by this build.
inline constexpr int kReportFormatVersion = 2;

/// SESSION/results/<variant>.
std::filesystem::path runResultsDirectory(const std::filesystem::path& session_dir, const std::string& variant);

/// report.json's text (two-space indent, final newline).
std::string formatReportJson(const ProcessReport& report);

/// report.md's text: the tables with units, and what the paper reports next to ours where it has a number.
std::string formatReportMarkdown(const ProcessReport& report);

/// Writes the whole results directory `dir` (see the file comment), replacing an existing one. Missing parents
/// are created. On any error `dir` is unchanged and the temp directory removed.
[[nodiscard]] Status writeRunResults(const std::filesystem::path& dir, const PipelineResult& result,
                                     const ProcessReport& report);

/// Reads back a directory written by writeRunResults: what the inspector shows of a run. The settings are the
/// defaults with report.json's settings over them (the EKF's sensor sigmas and the registration's other knobs
/// are not stored); position_sigma_m is empty (not stored); read terrain models have the identity T_B_L
/// (terrain_store.h). Everything else equals the written result: poses, registrations and JSON numbers exactly,
/// the map at the precision of map.pcd (float coordinates), the trajectory at TUM's (the rotation goes through a
/// quaternion). Errors name the file and the place: a missing or truncated file, a bad key, a report.json of
/// another format version ("re-run tilam process"), a map.pcd whose size differs from report.json's. Thread-safe.
Result<PipelineResult> readRunResults(const std::filesystem::path& dir);

/// The "observability" section of a report.json (core/pipeline/run_observability.h; infinite sigmas are stored as
/// null); empty for reports written before it had one. Errors name the file and the place.
Result<std::optional<RunObservability>> readReportObservability(const std::filesystem::path& report_json);

}  // namespace tilam

#pragma once
// What `tilam process` writes: SESSION/results/<variant>/ with
//
//   trajectory.tum     the EKF pose at every IMU tick (session clock, the one ground_truth.csv uses)
//   map.pcd            the global map in W, deduplicated: x y z intensity, line = scan index, ground = the
//                      pipeline's ground split (1 ground, 0 non-ground)
//   terrain/NNN.json   each terrain model the run built, from scan NNN (surface: also NNN.png, the 16-bit
//                      height map, and NNN-slope.png; see terrain_store.h)
//   report.json        Tables 1-3, ATE/RPE, per-scan outcomes (format "tilam-report", version 1)
//   report.md          the same as Markdown
//
// The directory is written next to its final place and swapped in whole (like a session), so a reader never
// sees a half-written result, and a failed write leaves the previous results untouched.

#include <filesystem>
#include <string>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/core/result.h"

namespace tilam {

/// The format version of report.json written by this build.
inline constexpr int kReportFormatVersion = 1;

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

}  // namespace tilam

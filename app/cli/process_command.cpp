// tilam process / tilam compare: the TILAM pipeline and its baselines over recorded sessions.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/console.h"
#include "cli/pipeline_options.h"
#include "tilam/core/format.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/results_store.h"
#include "tilam/io/session_store.h"

namespace tilam::cli {
namespace {

struct ProcessOptions {
  std::string session;
  std::string method = "tilam";
  std::string out;
  PipelineOptions pipeline;
  bool json = false;
};

struct CompareOptions {
  std::vector<std::string> sessions;
  std::vector<std::string> methods = {"tilam", "icp-slam", "odometry"};
  bool ablations = true;
  PipelineOptions pipeline;
  std::string markdown_out, json_out;
};

Result<Session> loadSession(const std::string& dir) {
  ProgressBar bar("read " + dir);
  Result<Session> session = readSession(dir, bar.callback());
  if (!session) return session.error();
  return session;
}

// One run: pipeline, report (with Table 3 for TILAM when asked), results written. Errors do not name the session
// or the run: process puts them in its message, compare in the run's row.
struct RunOutput {
  ProcessReport report;
  std::string results_dir;
};

Result<RunOutput> runOne(const std::string& session_dir, const Session& session, const PipelineSettings& settings,
                         const PipelineOptions& o, bool convergence) {
  const std::string variant = runVariantName(settings);
  Result<PipelineResult> result = [&] {
    ProgressBar bar(variant);
    return runPipeline(session, settings, bar.callback());
  }();
  if (!result) return result.error();
  ProcessReport report = makeReport(session, *result);
  if (convergence && settings.method == LocalizationMethod::Tilam && settings.terrain_update &&
      settings.initial_position_error_m.isZero()) {
    std::vector<Eigen::Vector3d> errors;
    for (double e : o.convergence_errors) errors.push_back(Eigen::Vector3d::Constant(e));
    ProgressBar bar(variant + " convergence");
    Result<std::vector<ConvergenceRow>> rows =
        convergenceStudy(session, settings, *result, errors, o.convergence_threshold_m, bar.callback());
    if (!rows) return rows.error();
    report.convergence = std::move(rows).value();
  }
  RunOutput out;
  out.results_dir = runResultsDirectory(session_dir, variant).string();
  if (Status s = writeRunResults(out.results_dir, *result, report); !s) return s.error();
  out.report = std::move(report);
  return out;
}

std::string summaryLine(const ProcessReport& r) {
  std::string line = r.variant + ": " + std::to_string(r.num_scans_used) + "/" + std::to_string(r.num_scans) +
                     " scans, " + std::to_string(r.num_icp_accepted) + "/" + std::to_string(r.num_icp_matches) +
                     " ICP matches accepted";
  if (r.markers)
    line += ", marker error d mean " + formatFixed(r.markers->d.mean_m, 4) + " m (max " +
            formatFixed(r.markers->d.max_abs_m, 4) + " m)";
  if (r.trajectory_errors) line += ", ATE RMSE " + formatFixed(r.trajectory_errors->ate.rms_m, 4) + " m";
  line += ", time " + formatFixed(r.timing.total_s, 3) + " s";
  return line;
}

// The initial-position search's outcome in one line.
std::string searchLine(const InitialSearchRecord& rec) {
  const InitialSearchResult& q = rec.search;
  std::string line = "initial search: " + q.reason;
  if (q.status == InitialSearchStatus::NoTerrain) return line;
  line += "; " + std::to_string(q.places) + " places over " + formatFixed(rec.window_m, 2) + " m, " +
          std::to_string(q.hypotheses) + " hypotheses, " + formatFixed(q.search_s * 1000.0, 1) + " ms";
  if (q.accepted())
    line += "; EKF moved by " + formatFixed((rec.position_after_W - rec.position_before_W).head<2>().norm(), 3) +
            " m at t = " + formatFixed(rec.t_s, 1) + " s";
  return line;
}

int runProcess(const ProcessOptions& o) {
  Result<PipelineSettings> settings = pipelineSettings(o.pipeline, o.method);
  if (!settings) return fail(settings.message());
  Result<Session> session = loadSession(o.session);
  if (!session) return fail(session.message());
  Result<RunOutput> run = runOne(o.session, *session, *settings, o.pipeline, !o.pipeline.no_convergence);
  if (!run) return fail(run.error().withContext(o.session + ": " + runVariantName(*settings)).message());
  if (!o.out.empty()) {
    // --out copies the report elsewhere as well (the results directory is always written).
    if (Status s = writeFileAtomically(o.out, formatReportJson(run->report)); !s) return fail(s.message());
  }
  if (o.json) {
    std::cout << formatReportJson(run->report);
  } else {
    std::cout << summaryLine(run->report) << "\n";
    if (run->report.initial_search) std::cout << "  " << searchLine(*run->report.initial_search) << "\n";
    for (const ConvergenceRow& c : run->report.convergence) {
      std::cout << "  initial error " << formatFixed(c.initial_error_m.x(), 2) << " m per axis: "
                << (c.period_s >= 0.0 ? "converges in " + formatFixed(c.period_s, 1) + " s"
                                      : std::string("does not converge"))
                << ", " << formatFixed(c.distance_at_next_scan_m, 3) << " m off at the next scan";
      if (c.initial_search) {
        std::cout << "; search " << toString(c.initial_search->search.status);
        if (std::isfinite(c.search_error_after_m))
          std::cout << ", horizontal error " << formatFixed(c.search_error_before_m, 3) << " -> "
                    << formatFixed(c.search_error_after_m, 3) << " m";
      }
      std::cout << "\n";
    }
    std::cout << "results: " << run->results_dir << "\n";
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------------------
// compare

// One run of one session: its report, or why it failed (a session that cannot be read fails every run).
struct Row {
  std::string session;
  std::string variant;
  bool ablation = false;  ///< one of TILAM's ablations, not a method's own run (it does not compete for best)
  std::optional<ProcessReport> report;
  std::string error;  ///< when there is no report
};

// Free text in a table cell: a '|' would end the cell and a line break the table.
std::string markdownCell(const std::string& text) {
  std::string cell;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '|') {
      cell += "\\|";
    } else if (c == '\n' || c == '\r') {
      cell += "<br>";
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cell += c;
    }
  }
  return cell;
}

std::string comparisonMarkdown(const std::vector<Row>& rows, const std::vector<std::string>& variants) {
  std::string md =
      "| session | run | scans used | ICP matches | mean d (m) | var d (m²) | max d (m) | mean x | mean y | "
      "mean z | ATE RMSE (m) | localization (s) | matching (s) | total (s) |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    md += "| " + markdownCell(row.session) + " | " + row.variant + " | ";
    if (!row.report) {
      md += "failed: " + markdownCell(row.error) + " | | | | | | | | | | | |\n";
      continue;
    }
    const ProcessReport& r = *row.report;
    md += std::to_string(r.num_scans_used) + " | " + std::to_string(r.num_icp_accepted) + "/" +
          std::to_string(r.num_icp_matches) + " | ";
    if (r.markers) {
      const MarkerErrors& m = *r.markers;
      md += formatFixed(m.d.mean_m, 4) + " | " + formatFixed(m.d.variance_m2, 5) + " | " +
            formatFixed(m.d.max_abs_m, 4) + " | " + formatFixed(m.x.mean_m, 4) + " | " + formatFixed(m.y.mean_m, 4) +
            " | " + formatFixed(m.z.mean_m, 4) + " | ";
    } else {
      md += "| | | | | | ";
    }
    md += (r.trajectory_errors ? formatFixed(r.trajectory_errors->ate.rms_m, 4) : std::string()) + " | " +
          formatFixed(r.timing.localization_total_s, 4) + " | " + formatFixed(r.timing.matching_total_s, 4) + " | " +
          formatFixed(r.timing.total_s, 4) + " |\n";
  }
  // Means over the sessions (the paper averages five trials), of the runs that succeeded.
  std::size_t num_sessions = 0;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (i == 0 || rows[i].session != rows[i - 1].session) ++num_sessions;
  if (num_sessions > 1) {
    md += "\nMean over " + std::to_string(num_sessions) + " sessions:\n\n";
    md += "| run | mean d (m) | var d (m²) | mean x | mean y | mean z | ICP matches | total (s) | best on | failed |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& v : variants) {
      double d = 0, var = 0, x = 0, y = 0, z = 0, total = 0, matches = 0;
      int n = 0, best = 0, failed = 0;
      for (const Row& row : rows) {
        if (row.variant != v) continue;
        if (!row.report) ++failed;
        if (!row.report || !row.report->markers) continue;
        const MarkerErrors& m = *row.report->markers;
        d += m.d.mean_m, var += m.d.variance_m2, x += m.x.mean_m, y += m.y.mean_m, z += m.z.mean_m;
        total += row.report->timing.total_s;
        matches += static_cast<double>(row.report->num_icp_matches);
        ++n;
        // Best among the three methods of the same session (ablations do not compete).
        bool is_best = true;
        for (const Row& other : rows)
          if (other.session == row.session && other.report && other.report->markers && other.variant != v &&
              !other.ablation && other.report->markers->d.mean_m < m.d.mean_m)
            is_best = false;
        if (is_best) ++best;
      }
      if (n == 0 && failed == 0) continue;
      md += "| " + v + " | ";
      if (n > 0)
        md += formatFixed(d / n, 4) + " | " + formatFixed(var / n, 5) + " | " + formatFixed(x / n, 4) + " | " +
              formatFixed(y / n, 4) + " | " + formatFixed(z / n, 4) + " | " + formatFixed(matches / n, 1) + " | " +
              formatFixed(total / n, 4) + " | " + std::to_string(best) + " of " + std::to_string(n) + " | ";
      else
        md += "| | | | | | | | ";
      md += std::to_string(failed) + " |\n";
    }
  }
  return md;
}

std::string convergenceMarkdown(const std::vector<Row>& rows) {
  std::string md;
  for (const Row& row : rows) {
    if (!row.report || row.report->convergence.empty()) continue;
    const std::vector<ConvergenceRow>& convergence = row.report->convergence;
    if (md.empty()) {
      md = "\nTable 3 (TILAM, convergence period from the start of the motion, threshold " +
           formatFixed(convergence[0].threshold_m, 3) + " m):\n\n| session |";
      for (const ConvergenceRow& c : convergence) md += " " + formatFixed(c.initial_error_m.x(), 2) + " m |";
      md += "\n|---|";
      for (std::size_t i = 0; i < convergence.size(); ++i) md += "---|";
      md += "\n";
    }
    md += "| " + markdownCell(row.session) + " |";
    for (const ConvergenceRow& c : convergence) {
      md += " " + (c.period_s >= 0.0 ? formatFixed(c.period_s, 1) + " s" : std::string("no"));
      // With --init-search: its outcome and the horizontal error before and after it (at the window's end).
      if (c.initial_search) {
        md += "; " + std::string(toString(c.initial_search->search.status));
        if (std::isfinite(c.search_error_after_m))
          md += " " + formatFixed(c.search_error_before_m, 2) + " → " + formatFixed(c.search_error_after_m, 2) + " m";
      }
      md += " |";
    }
    md += "\n";
  }
  // The paper's row where the columns are the paper's errors (0.1 to 0.4 m per axis).
  const auto paperColumns = [&rows] {
    for (const Row& row : rows) {
      if (!row.report || row.report->convergence.empty()) continue;
      const std::vector<ConvergenceRow>& c = row.report->convergence;
      if (c.size() != 4) return false;
      for (std::size_t i = 0; i < 4; ++i)
        if (std::abs(c[i].initial_error_m.x() - 0.1 * static_cast<double>(i + 1)) > 1e-9) return false;
      return true;
    }
    return false;
  };
  if (!md.empty() && paperColumns()) md += "| paper | 3.5 s | 4 s | 28 s | 32 s |\n";
  return md;
}

// Every run's report; a failed run as {"session", "variant", "failed": true, "error"}, its session named by the
// directory (an unread session has no name). Each entry has "session_dir" too: the reports' "session" is the
// manifest's name, which does not tell copies of one session apart nor match a failed entry.
nlohmann::json comparisonJson(const std::vector<Row>& rows) {
  nlohmann::json all = nlohmann::json::array();
  for (const Row& row : rows) {
    nlohmann::json entry =
        row.report ? nlohmann::json::parse(formatReportJson(*row.report))
                   : nlohmann::json{
                         {"session", row.session}, {"variant", row.variant}, {"failed", true}, {"error", row.error}};
    entry["session_dir"] = row.session;
    all.push_back(std::move(entry));
  }
  return all;
}

int runCompare(const CompareOptions& o) {
  std::vector<PipelineSettings> runs;
  std::vector<bool> ablation;
  for (const std::string& method : o.methods) {
    Result<PipelineSettings> s = pipelineSettings(o.pipeline, method);
    if (!s) return fail(s.message());
    runs.push_back(*s);
    ablation.push_back(false);
    if (o.ablations && s->method == LocalizationMethod::Tilam) {
      PipelineSettings no_terrain = *s;
      no_terrain.terrain_update = false;
      runs.push_back(no_terrain);
      PipelineSettings other = *s;
      other.terrain = s->terrain == TerrainModelKind::Surface ? TerrainModelKind::Paper : TerrainModelKind::Surface;
      runs.push_back(other);
      ablation.insert(ablation.end(), 2, true);
    }
  }
  std::vector<std::string> variants;
  for (const PipelineSettings& run : runs) variants.push_back(runVariantName(run));

  // A failed run or session does not stop the comparison: the others are still worth having (one ablation of one
  // seed can fail where the rest run).
  std::vector<Row> rows;
  for (const std::string& dir : o.sessions) {
    Result<Session> session = loadSession(dir);
    if (!session) {
      std::cerr << "  " << dir << ": not read, its runs fail: " << session.message() << "\n";
      for (std::size_t i = 0; i < runs.size(); ++i)
        rows.push_back({dir, variants[i], ablation[i], std::nullopt, session.message()});
      continue;
    }
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const PipelineSettings& run = runs[i];
      const bool convergence = !o.pipeline.no_convergence && run.method == LocalizationMethod::Tilam &&
                               run.terrain_update && run.terrain == TerrainModelKind::Surface;
      Result<RunOutput> out = runOne(dir, *session, run, o.pipeline, convergence);
      if (!out) {
        std::cerr << "  " << dir << ": " << variants[i] << " failed: " << out.message() << "\n";
        rows.push_back({dir, variants[i], ablation[i], std::nullopt, out.message()});
        continue;
      }
      std::cerr << "  " << dir << ": " << summaryLine(out->report) << "\n";
      rows.push_back({dir, variants[i], ablation[i], std::move(out->report), {}});
    }
  }
  const std::string md = comparisonMarkdown(rows, variants) + convergenceMarkdown(rows);
  std::cout << md;
  if (!o.markdown_out.empty()) {
    if (Status s = writeFileAtomically(o.markdown_out, md); !s) return fail(s.message());
  }
  if (!o.json_out.empty()) {
    if (Status s = writeFileAtomically(o.json_out, comparisonJson(rows).dump(2) + "\n"); !s) return fail(s.message());
  }
  const auto failed = [](const Row& row) { return !row.report; };
  const auto first_failed = std::find_if(rows.begin(), rows.end(), failed);
  if (first_failed != rows.end())
    return fail("compare: " + std::to_string(std::count_if(rows.begin(), rows.end(), failed)) + " of " +
                std::to_string(rows.size()) + " runs failed (the first: " + first_failed->session + ": " +
                first_failed->variant + ": " + first_failed->error + ")");
  return kExitOk;
}

}  // namespace

void addProcessCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ProcessOptions>();
  CLI::App* cmd = app.add_subcommand(
      "process",
      "Localize and map a session: the TILAM EKF (encoders + IMU, terrain-inclination constraint between scans)\n"
      "with ICP at the scans about 6 m apart, or a baseline. Writes SESSION/results/<run>/: trajectory.tum,\n"
      "map.pcd, terrain/NNN.json (+ .png height maps), report.json and report.md (Tables 1-3, ATE/RPE).");
  cmd->add_option("SESSION", o->session, "Session directory (see tilam simulate)")->required();
  cmd->add_option("--method", o->method,
                  "tilam (the paper's method), icp-slam (the paper's baseline: dead reckoning, ICP at a scan every\n"
                  "3 m), odometry (dead reckoning alone)")
      ->check(CLI::IsMember({"tilam", "icp-slam", "odometry"}))
      ->capture_default_str();
  addPipelineOptions(cmd, o->pipeline);
  cmd->add_option("--out", o->out, "Also write report.json here");
  cmd->add_flag("--json", o->json, "Print report.json instead of the summary");
  cmd->callback([o, &exit_code] { exit_code = runProcess(*o); });
}

void addCompareCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Run the methods on one or more sessions and print them side by side (Table 1 at the markers, ICP\n"
      "matches, Table 2 times; Table 3 for TILAM), with the mean over the sessions when there are several (the\n"
      "paper averages five trials). Each run's results are written as by tilam process.");
  cmd->add_option("SESSION", o->sessions, "Session directories")->required();
  cmd->add_option("--methods", o->methods, "Methods to run")
      ->delimiter(',')
      ->check(CLI::IsMember({"tilam", "icp-slam", "odometry"}))
      ->capture_default_str();
  cmd->add_flag("!--no-ablations", o->ablations,
                "Skip TILAM's ablations (without the terrain update; with the other terrain model)");
  addPipelineOptions(cmd, o->pipeline);
  cmd->add_option("--markdown", o->markdown_out, "Write the comparison as Markdown here");
  cmd->add_option("--json", o->json_out, "Write every run's report as one JSON array here");
  cmd->callback([o, &exit_code] { exit_code = runCompare(*o); });
}

}  // namespace tilam::cli

// tilam study: the operating-envelope study. On which terrain, with which odometry, does the terrain
// aid pay? Simulates the paper scenario over a grid of conditions (encoder slip x relief x slip model x seeds),
// runs the methods on every session and tabulates TILAM's error against each baseline's.
//
// Sessions are simulated in memory and dropped after their runs; the sessions run in parallel (--jobs), each on a
// TBB arena of one thread (so the simulator's ray casting and the terrain fits do not spread over the other jobs'
// cores) and with one registration thread. Each session's results go to DIR/runs/<cell>-seed<k>.json as soon as
// it is done (atomically), with a fingerprint of what determines them; a rerun reuses the files whose fingerprint
// matches, so a stopped study resumes. study.json, study.md and the heat maps are made from the runs files alone.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/console.h"
#include "cli/pipeline_options.h"
#include "cli/study_stats.h"
#include "tilam/app/source_revision.h"
#include "tilam/app/version.h"
#include "tilam/core/format.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/heatmap_image.h"

namespace tilam::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kStudyFormatVersion = 1;
constexpr const char* kScenario = "paper";

// ---------------------------------------------------------------------------------------------------------
// Estimator upgrades: switchable changes to the pipeline's settings, applied to every method alike. Each gives
// one more variant per method ("tilam+scale", "icp-slam+scale", ...), run on the upgrade sub-grid only
// (--upgrade-slips x --upgrade-reliefs x every slip model x every seed).
//
// To add one: a PipelineSettings knob first, then an entry here. The name becomes part of the variants' names and
// of every runs file's fingerprint, so the sessions of the sub-grid are recomputed on the next run and the others
// are reused.
struct Upgrade {
  const char* name;
  const char* description;
  void (*apply)(PipelineSettings&);
  /// False where the upgrade cannot change a run of these settings (the model-tilt states of a run without
  /// terrain constraints): that variant is then the base variant's run, not run again.
  bool (*changes)(const PipelineSettings&) = [](const PipelineSettings&) { return true; };
};
const std::vector<Upgrade>& upgrades() {
  static const std::vector<Upgrade> kUpgrades = {
      {"scale", "the EKF estimates the odometry scale (--estimate-scale)",
       [](PipelineSettings& s) { s.ekf.estimate_odometry_scale = true; }},
      {"smooth", "the fixed-interval smoother over the whole run (--smooth)",
       [](PipelineSettings& s) { s.smooth = true; }},
      {"scale-smooth", "both",
       [](PipelineSettings& s) {
         s.ekf.estimate_odometry_scale = true;
         s.smooth = true;
       }},
      {"tilt", "the EKF estimates each terrain model's tilt (--estimate-tilt)",
       [](PipelineSettings& s) { s.ekf.estimate_model_tilt = true; },
       [](const PipelineSettings& s) { return s.method == LocalizationMethod::Tilam && s.terrain_update; }},
  };
  return kUpgrades;
}

// The baselines TILAM is compared with, in the tables' order.
const std::vector<std::string>& baselines() {
  static const std::vector<std::string> kBaselines = {"icp-slam", "tilam-no-terrain-update", "odometry"};
  return kBaselines;
}

// ---------------------------------------------------------------------------------------------------------
// Options and the grid.

struct StudyOptions {
  std::string out;
  std::vector<double> slips = {0.03, 0.06, 0.10, 0.15, 0.20};
  std::vector<double> reliefs = {1.0, 2.0, 3.0};
  std::vector<std::string> slip_models = {"constant", "slope"};
  std::string seeds = "1-5";
  std::vector<double> upgrade_slips = {0.03, 0.10, 0.20};
  std::vector<double> upgrade_reliefs = {1.0, 3.0};
  unsigned jobs = 0;
  bool force = false;
  std::string font;
};

// "1-5", "1,2,3", "1-3,7": the seeds, or an error text.
std::optional<std::vector<std::uint64_t>> parseSeeds(const std::string& text, std::string& error) {
  std::vector<std::uint64_t> seeds;
  std::size_t start = 0;
  const auto number = [](const std::string& s, std::uint64_t& v) {
    if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos) return false;
    v = std::stoull(s);
    return true;
  };
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const std::size_t dash = item.find('-');
    std::uint64_t a = 0, b = 0;
    if (dash == std::string::npos
            ? !number(item, a)
            : !number(item.substr(0, dash), a) || !number(item.substr(dash + 1), b) || b < a || b - a > 10000) {
      error = "'" + item + "' is not a seed or a range of seeds (e.g. 1-5 or 1,2,3)";
      return std::nullopt;
    }
    if (dash == std::string::npos) b = a;
    for (std::uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    start = comma + 1;
  }
  std::sort(seeds.begin(), seeds.end());
  seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
  return seeds;
}

template <class T>
void sortUnique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

bool contains(const std::vector<double>& values, double v) {
  return std::any_of(values.begin(), values.end(), [v](double x) { return std::abs(x - v) < 1e-9; });
}

// 0.1 -> "0.10", 0.125 -> "0.125", 2 -> "2": at least `min_digits` decimals, more when the value needs them.
std::string number(double v, int min_digits) {
  for (int digits = min_digits; digits < 6; ++digits) {
    const std::string s = formatFixed(v, digits);
    if (std::abs(std::stod(s) - v) < 1e-9) return s;
  }
  return formatFixed(v, 6);
}
std::string slipText(double slip) { return number(slip, 2); }
std::string reliefText(double relief) { return number(relief, 0); }

struct Condition {
  double slip = 0.0;
  double relief = 1.0;
  std::string slip_model;
  std::uint64_t seed = 1;

  std::string cell() const { return "slip" + slipText(slip) + "-relief" + reliefText(relief) + "-" + slip_model; }
  std::string file() const { return cell() + "-seed" + std::to_string(seed) + ".json"; }
  std::string describe() const {
    return "slip " + slipText(slip) + " relief " + reliefText(relief) + " " + slip_model + " seed " +
           std::to_string(seed);
  }
};

struct Variant {
  std::string name;
  PipelineSettings settings;
  std::string same_as;  ///< non-empty: this variant's run is that (earlier) variant's (Upgrade::changes)
};

// The variants of a session: the four base variants, plus each upgrade's on the upgrade sub-grid.
std::vector<Variant> variantsFor(const Condition& c, const StudyOptions& o) {
  PipelineOptions defaults;
  std::vector<Variant> base;
  for (const char* method : {"tilam", "tilam-no-terrain-update", "icp-slam", "odometry"}) {
    const bool no_terrain = std::string(method) == "tilam-no-terrain-update";
    Result<PipelineSettings> s = pipelineSettings(defaults, no_terrain ? "tilam" : method);
    if (!s) throw std::logic_error("study: default settings invalid: " + s.message());
    s->terrain_update = !no_terrain;
    s->registration.num_threads = 1;  // the jobs share the cores (--jobs)
    base.push_back({runVariantName(*s), *s, ""});
  }
  std::vector<Variant> all = base;
  if (contains(o.upgrade_slips, c.slip) && contains(o.upgrade_reliefs, c.relief)) {
    for (const Upgrade& u : upgrades()) {
      for (const Variant& v : base) {
        Variant up{v.name + "+" + u.name, v.settings, u.changes(v.settings) ? "" : v.name};
        u.apply(up.settings);
        all.push_back(up);
      }
    }
  }
  return all;
}

// Everything that determines a session's results.
json fingerprint(const Condition& c, const std::vector<Variant>& variants) {
  json vs = json::array();
  for (const Variant& v : variants) {
    const PipelineSettings& s = v.settings;
    vs.push_back({{"name", v.name},
                  {"method", toString(s.method)},
                  {"terrain", toString(s.terrain)},
                  {"terrain_update", s.terrain_update},
                  {"estimate_odometry_scale", s.ekf.estimate_odometry_scale},
                  {"estimate_model_tilt", s.ekf.estimate_model_tilt},
                  {"smooth", s.smooth},
                  {"same_as", v.same_as},
                  {"tilam_spacing_m", s.tilam_spacing_m},
                  {"icp_slam_spacing_m", s.icp_slam_spacing_m}});
  }
  json ups = json::array();
  for (const Upgrade& u : upgrades()) ups.push_back(u.name);
  return {{"study_format_version", kStudyFormatVersion},
          {"tilam_version", TILAM_VERSION},
          {"source_revision", TILAM_SOURCE_REVISION},
          {"scenario", kScenario},
          {"slip", c.slip},
          {"relief", c.relief},
          {"slip_model", c.slip_model},
          {"seed", c.seed},
          {"upgrades", ups},
          {"variants", vs}};
}

// ---------------------------------------------------------------------------------------------------------
// One session.

std::atomic<bool> g_interrupted{false};
extern "C" void onStudyInterrupt(int) {
  g_interrupted = true;
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
  std::signal(SIGTERM, SIG_DFL);
}

bool keepGoing(double, std::string_view) { return !g_interrupted; }

json optionalNumber(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

// Simulates the session and runs every variant; nullopt when interrupted.
std::optional<json> runSession(const Condition& c, const std::vector<Variant>& variants) {
  json out = {{"format", "tilam-study-session"},
              {"format_version", kStudyFormatVersion},
              {"fingerprint", fingerprint(c, variants)},
              {"condition",
               {{"scenario", kScenario},
                {"slip", c.slip},
                {"relief", c.relief},
                {"slip_model", c.slip_model},
                {"seed", c.seed},
                {"cell", c.cell()}}}};
  json runs = json::array();
  const auto fail_all = [&](const std::string& error) {
    for (const Variant& v : variants)
      runs.push_back(
          {{"variant", v.name}, {"method", toString(v.settings.method)}, {"failed", true}, {"error", error}});
  };
  const auto t0 = std::chrono::steady_clock::now();
  Result<sim::SimulatorConfig> config = sim::scenarioConfig(kScenario, c.seed);
  std::optional<Session> session;
  if (config) {
    config->odometry.slip_fraction = c.slip;
    config->world.relief = c.relief;
    Status st = sim::fromString(c.slip_model, config->slip_model);
    if (st) st = config->validate();
    if (!st) {
      fail_all("simulate: " + st.message());
    } else {
      Result<Session> s = sim::simulate(*config, keepGoing);
      if (g_interrupted) return std::nullopt;
      if (!s)
        fail_all("simulate: " + s.message());
      else
        session = std::move(s).value();
    }
  } else {
    fail_all("simulate: " + config.message());
  }
  out["simulation_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (session) {
    for (const Variant& v : variants) {
      json run = {{"variant", v.name}, {"method", toString(v.settings.method)}};
      if (!v.same_as.empty()) {
        const auto base =
            std::find_if(runs.begin(), runs.end(), [&](const json& r) { return r["variant"] == v.same_as; });
        if (base == runs.end()) throw std::logic_error("study: variant " + v.name + " refers to " + v.same_as);
        run = *base;
        run["variant"] = v.name;
        run["same_as"] = v.same_as;
        runs.push_back(std::move(run));
        continue;
      }
      try {
        Result<PipelineResult> result = runPipeline(*session, v.settings, keepGoing);
        if (g_interrupted) return std::nullopt;
        if (!result) {
          run["failed"] = true;
          run["error"] = result.message();
        } else {
          const ProcessReport r = makeReport(*session, *result);
          run["failed"] = false;
          run["mean_d_m"] = r.markers ? json(r.markers->d.mean_m) : json(nullptr);
          run["max_d_m"] = r.markers ? json(r.markers->d.max_abs_m) : json(nullptr);
          run["ate_rmse_m"] = r.trajectory_errors ? json(r.trajectory_errors->ate.rms_m) : json(nullptr);
          run["icp_accepted"] = r.num_icp_accepted;
          run["icp_matches"] = r.num_icp_matches;
          run["scans_used"] = r.num_scans_used;
          run["scans"] = r.num_scans;
          run["run_time_s"] = r.timing.total_s;
          if (!r.markers) {
            run["failed"] = true;
            run["error"] = "the session has no markers";
          }
        }
      } catch (const std::exception& e) {  // a broken precondition: record it, go on with the others
        run["failed"] = true;
        run["error"] = std::string("internal error: ") + e.what();
      }
      runs.push_back(std::move(run));
    }
  }
  out["runs"] = std::move(runs);
  out["session_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// A runs file that is complete and made by the same study; nullopt otherwise (with the reason).
std::optional<json> reusable(const fs::path& file, const json& expected_fingerprint, std::string& why) {
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    why = "new";
    return std::nullopt;
  }
  Result<std::string> bytes = readWholeFile(file);
  if (!bytes) {
    why = "unreadable";
    return std::nullopt;
  }
  json j = json::parse(*bytes, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "tilam-study-session" || !j.contains("runs") ||
      !j["runs"].is_array()) {
    why = "not a study session file";
    return std::nullopt;
  }
  if (!j.contains("fingerprint") || j["fingerprint"] != expected_fingerprint) {
    why = "made with other settings or another tilam";
    return std::nullopt;
  }
  return j;
}

std::string sessionLine(const Condition& c, const json& j) {
  std::string line = c.describe() + ":";
  bool first = true;
  for (const json& run : j["runs"]) {
    line += first ? " " : ", ";
    first = false;
    line += run["variant"].get<std::string>() + " ";
    if (run.value("failed", false))
      line += "FAILED (" + run.value("error", std::string()) + ")";
    else
      line += formatFixed(run["mean_d_m"].get<double>(), 3) + " m";
  }
  if (j.contains("session_s")) line += " (" + formatFixed(j["session_s"].get<double>(), 1) + " s)";
  return line;
}

// ---------------------------------------------------------------------------------------------------------
// The study's tables, from the runs files.

struct CellKey {
  std::string slip_model;
  double relief;
  double slip;
};

struct CellData {
  CellKey key;
  bool upgrade_cell = false;
  std::vector<std::string> variants;                                      // in the sessions' order
  std::map<std::string, std::vector<std::optional<double>>> mean_d;       // per seed (the grid's seeds)
  std::map<std::string, std::vector<std::optional<double>>> ate;          // per seed
  std::map<std::string, std::vector<std::optional<double>>> icp_matches;  // per seed
};

// The comparisons of a cell: TILAM against each baseline, and for each upgrade every variant+upgrade against the
// variant and tilam+upgrade against each baseline+upgrade.
std::vector<std::pair<std::string, std::string>> comparisons(const CellData& cell) {
  std::vector<std::pair<std::string, std::string>> pairs;
  const auto has = [&cell](const std::string& v) { return cell.mean_d.count(v) > 0; };
  for (const std::string& b : baselines())
    if (has("tilam") && has(b)) pairs.emplace_back("tilam", b);
  for (const Upgrade& u : upgrades()) {
    const std::string suffix = std::string("+") + u.name;
    for (const std::string& v : {std::string("tilam"), baselines()[0], baselines()[1], baselines()[2]})
      if (has(v + suffix) && has(v)) pairs.emplace_back(v + suffix, v);
    for (const std::string& b : baselines())
      if (has("tilam" + suffix) && has(b + suffix)) pairs.emplace_back("tilam" + suffix, b + suffix);
  }
  return pairs;
}

json summaryJson(const std::vector<std::optional<double>>& values) {
  const study::Summary s = study::summarize(values);
  json per_seed = json::array();
  for (const auto& v : values) per_seed.push_back(optionalNumber(v));
  return {{"per_seed", per_seed}, {"n", s.n}, {"mean", optionalNumber(s.mean)}, {"sd", optionalNumber(s.sd)}};
}

json pairedJson(const std::string& a, const std::string& b, const study::Paired& p) {
  return {{"variant", a},
          {"baseline", b},
          {"n", p.n},
          {"mean_variant_m", optionalNumber(p.mean_a)},
          {"mean_baseline_m", optionalNumber(p.mean_b)},
          {"ratio", optionalNumber(p.ratio)},
          {"mean_diff_m", optionalNumber(p.mean_diff)},
          {"spread_m", optionalNumber(p.spread)},
          {"worse_beyond_spread", p.worse_beyond_spread},
          {"better_beyond_spread", p.better_beyond_spread}};
}

struct StudyTables {
  std::vector<double> slips, reliefs;
  std::vector<std::string> slip_models;
  std::vector<std::uint64_t> seeds;
  std::vector<CellData> cells;  // slip model, relief, slip
  const CellData* find(const std::string& model, double relief, double slip) const {
    for (const CellData& c : cells)
      if (c.key.slip_model == model && std::abs(c.key.relief - relief) < 1e-9 && std::abs(c.key.slip - slip) < 1e-9)
        return &c;
    return nullptr;
  }
};

study::Paired compare(const CellData& cell, const std::string& a, const std::string& b) {
  const auto ia = cell.mean_d.find(a), ib = cell.mean_d.find(b);
  if (ia == cell.mean_d.end() || ib == cell.mean_d.end()) return {};
  return study::pairedComparison(ia->second, ib->second);
}

std::string seedsText(const std::vector<std::uint64_t>& seeds) {
  std::string s;
  for (std::size_t i = 0; i < seeds.size();) {
    std::size_t j = i;
    while (j + 1 < seeds.size() && seeds[j + 1] == seeds[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += std::to_string(seeds[i]) + (j > i ? "-" + std::to_string(seeds[j]) : "");
    i = j + 1;
  }
  return s;
}

std::string cellName(const CellKey& k) {
  return k.slip_model + " relief " + reliefText(k.relief) + " slip " + slipText(k.slip);
}

// Mean ICP matches of a variant over every cell (what "2 matches" and "5 matches" are in the tables' text).
std::string meanMatches(const StudyTables& t, const std::string& variant) {
  double sum = 0.0;
  int n = 0;
  for (const CellData& c : t.cells) {
    const auto it = c.icp_matches.find(variant);
    if (it == c.icp_matches.end()) continue;
    for (const auto& v : it->second)
      if (v) sum += *v, ++n;
  }
  return n == 0 ? "?" : formatFixed(sum / n, 1);
}

// "ratio ± spread" in ratio units, bold when worse and italic when better beyond the spread; a dash without data.
std::string ratioCell(const study::Paired& p) {
  if (!p.ratio) return "—";
  std::string cell = formatFixed(*p.ratio, 2);
  if (p.spread) cell += " ± " + formatFixed(*p.spread / *p.mean_b, 2);
  if (p.worse_beyond_spread) cell = "**" + cell + "**";
  if (p.better_beyond_spread) cell = "_" + cell + "_";
  return cell;
}

// Per upgrade, on its sub-grid: what it does to each method, and TILAM against the baselines when all have it.
std::string upgradesMarkdown(const StudyTables& t) {
  std::string md;
  for (const Upgrade& u : upgrades()) {
    const std::string x = std::string("+") + u.name;
    const std::vector<std::pair<std::string, std::string>> columns = {
        {"tilam" + x, "tilam"},
        {"tilam-no-terrain-update" + x, "tilam-no-terrain-update"},
        {"icp-slam" + x, "icp-slam"},
        {"tilam" + x, "tilam-no-terrain-update" + x},
        {"tilam" + x, "icp-slam" + x}};
    std::string rows;
    for (const CellData& c : t.cells) {
      if (!c.upgrade_cell || !c.mean_d.count("tilam" + x)) continue;
      rows += "| " + c.key.slip_model + " | " + reliefText(c.key.relief) + " | " + slipText(c.key.slip) + " |";
      for (const auto& [a, b] : columns) rows += " " + ratioCell(compare(c, a, b)) + " |";
      rows += "\n";
    }
    if (rows.empty()) continue;
    md += std::string("\n### Upgrade ") + u.name + ": " + u.description +
          "\n\nMean error ratios (± spread) on the upgrade sub-grid.\n\n";
    md += "| slip model | relief | slip |";
    for (const auto& [a, b] : columns) md += " " + a + " / " + b + " |";
    md += "\n|---|---|---|---|---|---|---|---|\n" + rows;
  }
  return md.empty() ? md : "\n## Estimator upgrades\n" + md;
}

std::string studyMarkdown(const StudyTables& t, const json& sessions_info) {
  std::string md = "# Operating-envelope study: where does the terrain aid pay?\n\n";
  md += "Scenario `paper` (a scan every 3 m; TILAM uses every other one), seeds " + seedsText(t.seeds) + "; " +
        std::to_string(sessions_info["total"].get<int>()) + " sessions (" +
        std::to_string(sessions_info["reused"].get<int>()) + " reused from runs/), " +
        std::to_string(sessions_info["failed_runs"].get<int>()) + " failed runs. Error: the mean marker error d " +
        "of a run (Table 1), averaged over the seeds.\n\n";
  md +=
      "**Spread**: the seed-to-seed sample standard deviation of the paired difference tilam - baseline (the same "
      "session for both). TILAM is *worse beyond the spread* where the mean difference exceeds it, *better beyond "
      "the spread* where it is below minus it. In the ratio tables the spread is given in ratio units (spread / "
      "the baseline's mean); **bold**: worse beyond the spread, _italic_: better beyond the spread.\n\n";

  const std::string tm = meanMatches(t, "tilam"), im = meanMatches(t, "icp-slam");
  std::vector<std::string> beats, worse_than_no_terrain;
  for (const CellData& c : t.cells) {
    if (compare(c, "tilam", "icp-slam").better_beyond_spread) beats.push_back(cellName(c.key));
    if (compare(c, "tilam", "tilam-no-terrain-update").worse_beyond_spread)
      worse_than_no_terrain.push_back(cellName(c.key));
  }
  const auto list = [](const std::vector<std::string>& v) {
    if (v.empty()) return std::string("none");
    std::string s;
    for (const std::string& x : v) s += (s.empty() ? "" : "; ") + x;
    return s;
  };
  md += "- Cells where TILAM (" + tm + " ICP matches) beats icp-slam (" + im +
        " matches) beyond the spread: " + list(beats) + ".\n";
  md += "- Cells where TILAM is worse than tilam-no-terrain-update by more than the spread: " +
        list(worse_than_no_terrain) + ".\n";

  for (const std::string& model : t.slip_models) {
    md += "\n## Slip model " + model + "\n";
    std::string header = "| relief \\ slip |", rule = "|---|";
    for (double s : t.slips) header += " " + slipText(s) + " |", rule += "---|";
    for (const std::string& b : baselines()) {
      md += "\n### TILAM / " + b + ": mean error ratio (± spread)\n\n" + header + "\n" + rule + "\n";
      for (double relief : t.reliefs) {
        md += "| " + reliefText(relief) + " |";
        for (double slip : t.slips) {
          const CellData* c = t.find(model, relief, slip);
          md += " " + ratioCell(c ? compare(*c, "tilam", b) : study::Paired{}) + " |";
        }
        md += "\n";
      }
    }
    // Absolute mean errors per variant.
    std::vector<std::string> variants;
    for (const CellData& c : t.cells)
      if (c.key.slip_model == model)
        for (const std::string& v : c.variants)
          if (std::find(variants.begin(), variants.end(), v) == variants.end()) variants.push_back(v);
    md += "\n### Mean marker error d (m) per variant (± sd over the seeds)\n\n| variant | relief |";
    std::string rule2 = "|---|---|";
    for (double s : t.slips) md += " slip " + slipText(s) + " |", rule2 += "---|";
    md += "\n" + rule2 + "\n";
    for (const std::string& v : variants) {
      for (double relief : t.reliefs) {
        std::string row = "| " + v + " | " + reliefText(relief) + " |";
        bool any = false;  // the upgrades' variants run on a sub-grid only: no row of dashes
        for (double slip : t.slips) {
          const CellData* c = t.find(model, relief, slip);
          std::string cell = "—";
          if (c && c->mean_d.count(v)) {
            const study::Summary s = study::summarize(c->mean_d.at(v));
            if (s.mean) cell = formatFixed(*s.mean, 3) + (s.sd ? " ± " + formatFixed(*s.sd, 3) : std::string());
            any = any || s.mean.has_value();
          }
          row += " " + cell + " |";
        }
        if (any) md += row + "\n";
      }
    }
  }
  md += upgradesMarkdown(t);
  md +=
      "\nHeat maps: `heatmap-<baseline>-<slip model>.png` (rows relief, columns slip; blue: TILAM better, red: "
      "worse; framed: beyond the spread). Per-session results: `runs/`.\n";
  return md;
}

json studyJson(const StudyTables& t, const StudyOptions& o, const json& sessions_info) {
  json ups = json::array();
  for (const Upgrade& u : upgrades()) ups.push_back({{"name", u.name}, {"description", u.description}});
  json j = {{"format", "tilam-study"},
            {"format_version", kStudyFormatVersion},
            {"tilam_version", TILAM_VERSION},
            {"grid",
             {{"scenario", kScenario},
              {"slips", t.slips},
              {"reliefs", t.reliefs},
              {"slip_models", t.slip_models},
              {"seeds", t.seeds},
              {"upgrade_grid", {{"slips", o.upgrade_slips}, {"reliefs", o.upgrade_reliefs}}},
              {"upgrades", ups}}},
            {"error", "mean marker error d of a run (m), per seed; mean and sd (sample) over the seeds"},
            {"spread",
             "sample standard deviation over the seeds of the paired difference variant - baseline of the mean marker "
             "error d (m); ratio = mean of the variant / mean of the baseline over the seeds where both ran; worse "
             "beyond the spread: mean difference > spread; better beyond the spread: mean difference < -spread"},
            {"baselines", baselines()},
            {"sessions", sessions_info}};
  json cells = json::array();
  for (const CellData& c : t.cells) {
    json variants = json::object();
    for (const std::string& v : c.variants)
      variants[v] = {{"mean_d_m", summaryJson(c.mean_d.at(v))}, {"ate_rmse_m", summaryJson(c.ate.at(v))}};
    json comps = json::array();
    for (const auto& [a, b] : comparisons(c)) comps.push_back(pairedJson(a, b, compare(c, a, b)));
    cells.push_back({{"slip_model", c.key.slip_model},
                     {"relief", c.key.relief},
                     {"slip", c.key.slip},
                     {"upgrade_cell", c.upgrade_cell},
                     {"variants", variants},
                     {"comparisons", comps}});
  }
  j["cells"] = cells;
  return j;
}

// Heat maps: one per baseline and slip model. Never fails the study: problems are reported on stderr.
void writeHeatmaps(const StudyTables& t, const fs::path& dir, const std::string& font, ProgressBar& bar) {
  bool font_reported = false;
  for (const std::string& model : t.slip_models) {
    for (const std::string& b : baselines()) {
      HeatmapSpec spec;
      spec.title = "TILAM vs " + b + ", slip model " + model + ": mean marker error ratio";
      spec.subtitle = "seeds " + seedsText(t.seeds) + "; ± the spread of the paired difference / " + b +
                      "'s mean; framed: beyond the spread";
      spec.x_label = "encoder slip F (1σ, fraction of the speed)";
      spec.y_label = "relief K (hills × K)";
      spec.colour_bar_label = "TILAM / " + b + " error";
      spec.font_path = font;
      for (double s : t.slips) spec.column_labels.push_back(slipText(s));
      for (double r : t.reliefs) spec.row_labels.push_back("K = " + reliefText(r));
      for (double relief : t.reliefs) {
        std::vector<HeatmapCell> row;
        for (double slip : t.slips) {
          HeatmapCell cell;
          const CellData* c = t.find(model, relief, slip);
          const study::Paired p = c ? compare(*c, "tilam", b) : study::Paired{};
          if (p.ratio) {
            cell.ratio = p.ratio;
            cell.text = formatFixed(*p.ratio, 2);
            if (p.spread) cell.subtext = "± " + formatFixed(*p.spread / *p.mean_b, 2);
            cell.outlined = p.worse_beyond_spread || p.better_beyond_spread;
          } else {
            cell.text = "n/a";
          }
          row.push_back(cell);
        }
        spec.cells.push_back(row);
      }
      const fs::path path = dir / ("heatmap-" + b + "-" + model + ".png");
      Result<HeatmapImage> image = renderHeatmap(spec);
      if (!image) {
        bar.printLine("tilam: " + path.string() + ": not drawn: " + image.message());
        continue;
      }
      if (!image->text_drawn && !font_reported) {
        bar.printLine("tilam: heat maps drawn without text: " + image->font_note);
        font_reported = true;
      }
      if (Status s = writeHeatmapPng(path, *image); !s) bar.printLine("tilam: heat map not written: " + s.message());
    }
  }
}

// ---------------------------------------------------------------------------------------------------------

int runStudy(StudyOptions o) {
  std::string seed_error;
  const std::optional<std::vector<std::uint64_t>> seeds = parseSeeds(o.seeds, seed_error);
  if (!seeds) return fail("--seeds: " + seed_error);  // the validator has refused it already
  sortUnique(o.slips);
  sortUnique(o.reliefs);
  sortUnique(o.upgrade_slips);
  sortUnique(o.upgrade_reliefs);
  {
    std::vector<std::string> models;  // constant before slope, as given otherwise
    for (const char* m : {"constant", "slope"})
      if (std::find(o.slip_models.begin(), o.slip_models.end(), m) != o.slip_models.end()) models.push_back(m);
    o.slip_models = models;
  }

  std::vector<Condition> conditions;
  for (const std::string& model : o.slip_models)
    for (double relief : o.reliefs)
      for (double slip : o.slips)
        for (std::uint64_t seed : *seeds) conditions.push_back({slip, relief, model, seed});

  const fs::path dir = o.out, runs_dir = dir / "runs";
  std::error_code ec;
  fs::create_directories(runs_dir, ec);
  if (ec) return fail(runs_dir.string() + ": cannot create: " + ec.message());
  // Temp files of a study that was killed mid-write (atomic_file's ".<name>.tmp-*").
  for (const fs::directory_entry& e : fs::directory_iterator(runs_dir, ec))
    if (e.path().filename().string().rfind('.', 0) == 0 &&
        e.path().filename().string().find(".tmp-") != std::string::npos)
      fs::remove(e.path(), ec);

  // What can be reused, what must run.
  const std::size_t n = conditions.size();
  std::vector<std::optional<json>> results(n);
  std::vector<std::vector<Variant>> variants(n);
  std::vector<std::size_t> todo;
  std::map<std::string, int> recompute_reasons;
  for (std::size_t i = 0; i < n; ++i) {
    variants[i] = variantsFor(conditions[i], o);
    std::string why = "--force";
    if (!o.force) results[i] = reusable(runs_dir / conditions[i].file(), fingerprint(conditions[i], variants[i]), why);
    if (!results[i]) {
      todo.push_back(i);
      ++recompute_reasons[why];
    }
  }
  const unsigned jobs =
      std::max(1U, std::min<unsigned>(o.jobs > 0 ? o.jobs : std::max(1U, std::thread::hardware_concurrency()),
                                      static_cast<unsigned>(std::max<std::size_t>(todo.size(), 1))));
  std::string reasons;
  for (const auto& [why, count] : recompute_reasons)
    reasons += (reasons.empty() ? "" : ", ") + std::to_string(count) + " " + why;
  std::cerr << "study: " << n << " sessions (" << o.slip_models.size() << " slip models x " << o.reliefs.size()
            << " reliefs x " << o.slips.size() << " slips x " << seeds->size() << " seeds); reused "
            << (n - todo.size()) << " of " << n << " sessions; computing " << todo.size()
            << (todo.empty() ? "" : " (" + reasons + ") on " + std::to_string(jobs) + " jobs") << "\n";

  g_interrupted = false;
  std::signal(SIGINT, onStudyInterrupt);
  std::signal(SIGTERM, onStudyInterrupt);

  ProgressBar bar("study", true);
  std::mutex report_mutex;
  std::size_t done = 0;
  std::vector<std::string> write_errors;
  std::atomic<std::size_t> next{0};
  const auto t_start = std::chrono::steady_clock::now();
  const auto worker = [&] {
    // One thread per job: the simulator's and the terrain fits' parallel loops stay on it.
    tbb::task_arena arena(1);
    arena.execute([&] {
      for (std::size_t k = next++; k < todo.size() && !g_interrupted; k = next++) {
        const std::size_t i = todo[k];
        std::optional<json> r = runSession(conditions[i], variants[i]);
        if (!r) break;  // interrupted: nothing is written for this session
        Status st = writeFileAtomically(runs_dir / conditions[i].file(), r->dump(1) + "\n");
        std::lock_guard<std::mutex> lock(report_mutex);
        if (!st) write_errors.push_back(st.message());
        ++done;
        bar.printLine(sessionLine(conditions[i], *r));
        bar.callback()(static_cast<double>(done) / static_cast<double>(todo.size()),
                       std::to_string(done) + "/" + std::to_string(todo.size()) + " sessions");
        results[i] = std::move(r);
      }
    });
  };
  if (!todo.empty()) {
    bar.callback()(0.0, "0/" + std::to_string(todo.size()) + " sessions");
    std::vector<std::thread> threads;
    for (unsigned j = 0; j < jobs; ++j) threads.emplace_back(worker);
    for (std::thread& t : threads) t.join();
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (g_interrupted)
    return fail("study interrupted: " + std::to_string(done) + " of " + std::to_string(todo.size()) +
                " sessions computed and kept in " + runs_dir.string() + "; run the same command again to resume");
  if (!write_errors.empty()) return fail(write_errors.front());

  // The tables, from the sessions' JSON (as written or as read back).
  StudyTables t;
  t.slips = o.slips;
  t.reliefs = o.reliefs;
  t.slip_models = o.slip_models;
  t.seeds = *seeds;
  int failed_runs = 0;
  std::string first_failure;
  for (const std::string& model : o.slip_models) {
    for (double relief : o.reliefs) {
      for (double slip : o.slips) {
        CellData cell;
        cell.key = {model, relief, slip};
        for (std::size_t si = 0; si < seeds->size(); ++si) {
          const Condition c{slip, relief, model, (*seeds)[si]};
          const auto it = std::find_if(conditions.begin(), conditions.end(),
                                       [&c](const Condition& x) { return x.file() == c.file(); });
          const json& r = *results[static_cast<std::size_t>(it - conditions.begin())];
          cell.upgrade_cell = contains(o.upgrade_slips, slip) && contains(o.upgrade_reliefs, relief);
          for (const json& run : r["runs"]) {
            const std::string v = run["variant"].get<std::string>();
            if (!cell.mean_d.count(v)) {
              cell.variants.push_back(v);
              cell.mean_d[v].assign(seeds->size(), std::nullopt);
              cell.ate[v].assign(seeds->size(), std::nullopt);
              cell.icp_matches[v].assign(seeds->size(), std::nullopt);
            }
            if (run.value("failed", false)) {
              if (failed_runs++ == 0) first_failure = c.describe() + ": " + v + ": " + run.value("error", "");
              continue;
            }
            cell.mean_d[v][si] = run["mean_d_m"].get<double>();
            if (run["ate_rmse_m"].is_number()) cell.ate[v][si] = run["ate_rmse_m"].get<double>();
            cell.icp_matches[v][si] = run["icp_matches"].get<double>();
          }
        }
        t.cells.push_back(std::move(cell));
      }
    }
  }
  const json sessions_info = {{"total", static_cast<int>(n)},
                              {"reused", static_cast<int>(n - todo.size())},
                              {"computed", static_cast<int>(todo.size())},
                              {"jobs", jobs},
                              {"compute_s", elapsed},
                              {"failed_runs", failed_runs}};
  if (Status s = writeFileAtomically(dir / "study.json", studyJson(t, o, sessions_info).dump(2) + "\n"); !s)
    return fail(s.message());
  if (Status s = writeFileAtomically(dir / "study.md", studyMarkdown(t, sessions_info)); !s) return fail(s.message());
  writeHeatmaps(t, dir, o.font, bar);
  bar.printLine("study: " + std::to_string(n - todo.size()) + " of " + std::to_string(n) + " sessions reused, " +
                std::to_string(todo.size()) + " computed in " + formatFixed(elapsed, 1) + " s; wrote " +
                (dir / "study.md").string() + ", study.json and " + std::to_string(3 * o.slip_models.size()) +
                " heat maps");
  if (failed_runs > 0)
    return fail("study: " + std::to_string(failed_runs) + " runs failed (the first: " + first_failure + ")");
  return kExitOk;
}

}  // namespace

void addStudyCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<StudyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "study",
      "The operating-envelope study: on which terrain, with which odometry, does the terrain aid pay?\n"
      "Simulates the paper scenario (a scan every 3 m; TILAM uses every other one) in memory for every condition of\n"
      "the grid -- encoder slip F (--slips) x relief K (--reliefs) x slip model (--slip-models) x seed (--seeds);\n"
      "by default 5 x 3 x 2 x 5 = 150 sessions -- and runs on each session the variants tilam,\n"
      "tilam-no-terrain-update (the same ICP budget), icp-slam (ICP every 3 m) and odometry, plus each estimator\n"
      "upgrade's variants (method+upgrade) on the upgrade sub-grid (--upgrade-slips x --upgrade-reliefs x both\n"
      "models x the seeds: +scale, the odometry-scale state; +smooth, the fixed-interval smoother;\n"
      "+scale-smooth, both; +tilt, the terrain models' tilt states, which change TILAM's runs only: the others\n"
      "are their base variants' runs). Table 3 (convergence) is not part of the study.\n"
      "\n"
      "Writes in DIR: runs/<cell>-seed<k>.json per session as soon as it is done (per variant the mean and max\n"
      "marker error d, ATE RMSE, ICP matches accepted/run, scans used, run time, or failed + error; the\n"
      "condition, the seed and a fingerprint); study.json (per cell and variant the per-seed errors, mean and sd,\n"
      "and per baseline the ratio of TILAM's mean error to the baseline's, the spread -- the seed-to-seed sd of\n"
      "the paired difference tilam - baseline -- and whether TILAM is worse or better beyond it); study.md (per\n"
      "slip model the ratio tables and the absolute errors); heatmap-<baseline>-<slip model>.png.\n"
      "\n"
      "Resuming: a session whose runs file exists with the same fingerprint (condition, seed, variants, tilam\n"
      "version and source revision: results of other code are not reused) is reused, so a study that was\n"
      "stopped (Ctrl-C, a kill: only complete files are left) or grown by more seeds or cells goes on where it\n"
      "was; --force recomputes everything. A failed run is recorded and the study goes on; the exit code is\n"
      "then 1.");
  cmd->add_option("--out", o->out, "Study directory (created; runs/ inside it)")->required();
  cmd->add_option("--slips", o->slips, "Encoder slip F values, 1 sigma as a fraction of the speed (--slip of simulate)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  cmd->add_option("--reliefs", o->reliefs, "Relief K values: the hills' heights times K (--relief of simulate)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 6.0))
      ->capture_default_str();
  cmd->add_option("--slip-models", o->slip_models, "Slip models: constant, slope (--slip-model of simulate)")
      ->delimiter(',')
      ->check(CLI::IsMember({"constant", "slope"}))
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds: a range (1-5), a list (1,2,3) or both (1-3,7)")
      ->check(CLI::Validator(
          [](std::string& text) {
            std::string error;
            return parseSeeds(text, error) ? std::string() : error;
          },
          "SEEDS"))
      ->capture_default_str();
  cmd->add_option("--upgrade-slips", o->upgrade_slips,
                  "The upgrade sub-grid's slips (the estimator upgrades run there)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  cmd->add_option("--upgrade-reliefs", o->upgrade_reliefs, "The upgrade sub-grid's reliefs")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 6.0))
      ->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "Sessions run in parallel (0: one per core); each run uses one thread")
      ->check(CLI::Range(0, 256));
  cmd->add_flag("--force", o->force, "Recompute every session, even those whose runs file matches");
  cmd->add_option("--font", o->font,
                  "TrueType font of the heat maps' text (default: DejaVu Sans, fonts-dejavu-core); without one the\n"
                  "heat maps are drawn without text");
  cmd->callback([o, &exit_code] { exit_code = runStudy(*o); });
}

}  // namespace tilam::cli

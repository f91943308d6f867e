// tilam study: the statistics (by hand), and the command on a small grid, run as a subprocess: outputs consistent
// with the per-session files, heat maps, resuming, recomputing one session, bad options.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/study_stats.h"
#include "command_run.h"
#include "png_read.h"
#include "tilam/io/heatmap_image.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using tilam::test::CommandRun;
using tilam::test::quoted;
using tilam::test::scratch;
using tilam::test::slurp;
namespace study = tilam::cli::study;

CommandRun tilam(const std::string& args) { return tilam::test::runCommand(TILAM_CLI, args); }

// ---------------------------------------------------------------------------------------------------------
// Statistics against hand-computed values.

TEST(StudyStats, MeanAndSampleSdOverTheSeedsThatRan) {
  const study::Summary s = study::summarize({1.0, 2.0, std::nullopt, 6.0});
  EXPECT_EQ(s.n, 3U);
  EXPECT_DOUBLE_EQ(*s.mean, 3.0);
  // deviations -2, -1, 3: (4 + 1 + 9) / 2 = 7
  EXPECT_DOUBLE_EQ(*s.sd, std::sqrt(7.0));
  const study::Summary one = study::summarize({std::nullopt, 0.5});
  EXPECT_EQ(one.n, 1U);
  EXPECT_DOUBLE_EQ(*one.mean, 0.5);
  EXPECT_FALSE(one.sd);
  EXPECT_FALSE(study::summarize({std::nullopt}).mean);
}

TEST(StudyStats, PairedSpreadIsTheSdOfTheDifferencesOverTheCommonSeeds) {
  // Seeds: a = 0.10 0.12 0.20 (fails) 0.30; b = 0.08 0.10 (fails) 0.50 0.22.
  const std::vector<std::optional<double>> a = {0.10, 0.12, 0.20, std::nullopt, 0.30};
  const std::vector<std::optional<double>> b = {0.08, 0.10, std::nullopt, 0.50, 0.22};
  const study::Paired p = study::pairedComparison(a, b);
  ASSERT_EQ(p.n, 3U);  // seeds 1, 2, 5
  EXPECT_NEAR(*p.mean_a, (0.10 + 0.12 + 0.30) / 3, 1e-15);
  EXPECT_NEAR(*p.mean_b, (0.08 + 0.10 + 0.22) / 3, 1e-15);
  EXPECT_NEAR(*p.ratio, 0.52 / 0.40, 1e-12);
  // differences 0.02 0.02 0.08: mean 0.04, deviations -0.02 -0.02 0.04, sd = sqrt(0.0024 / 2)
  EXPECT_NEAR(*p.mean_diff, 0.04, 1e-15);
  EXPECT_NEAR(*p.spread, std::sqrt(0.0024 / 2), 1e-15);
  // 0.04 > 0.0346: worse beyond the spread.
  EXPECT_TRUE(p.worse_beyond_spread);
  EXPECT_FALSE(p.better_beyond_spread);
}

TEST(StudyStats, WorseOrBetterOnlyBeyondTheSpread) {
  // Differences 0.01 and 0.05: mean 0.03, spread 0.0283 -> worse; 0.01 and 0.09: mean 0.05, spread 0.0566 -> neither.
  EXPECT_TRUE(study::pairedComparison({0.11, 0.15}, {0.10, 0.10}).worse_beyond_spread);
  const study::Paired within = study::pairedComparison({0.11, 0.19}, {0.10, 0.10});
  EXPECT_FALSE(within.worse_beyond_spread);
  EXPECT_FALSE(within.better_beyond_spread);
  const study::Paired better = study::pairedComparison({0.05, 0.06, 0.05}, {0.10, 0.10, 0.11});
  EXPECT_TRUE(better.better_beyond_spread);
  EXPECT_FALSE(better.worse_beyond_spread);
  // One paired seed: no spread, no verdict, but a ratio.
  const study::Paired single = study::pairedComparison({0.3, std::nullopt}, {0.1, 0.2});
  EXPECT_EQ(single.n, 1U);
  EXPECT_FALSE(single.spread);
  EXPECT_FALSE(single.worse_beyond_spread);
  EXPECT_NEAR(*single.ratio, 3.0, 1e-12);
  // Identical differences: spread 0, any positive difference is beyond it.
  EXPECT_TRUE(study::pairedComparison({0.2, 0.3}, {0.1, 0.2}).worse_beyond_spread);
}

// ---------------------------------------------------------------------------------------------------------
// The command.

const std::vector<std::string> kVariants = {"tilam", "tilam-no-terrain-update", "icp-slam", "odometry"};
const std::vector<std::string> kBaselines = {"icp-slam", "tilam-no-terrain-update", "odometry"};
// The upgrades run on slip 0.20 only: the sessions at 0.03 have the four base variants, those at 0.20 each
// upgrade's as well.
const std::string kGrid =
    "--slips 0.03,0.2 --reliefs 1 --slip-models constant --seeds 1,2 --jobs 2 --upgrade-slips 0.2 --upgrade-reliefs 1";
const std::vector<std::string> kUpgrades = {"scale", "smooth", "scale-smooth", "tilt"};

std::vector<std::string> variantsAt(const std::string& slip) {
  std::vector<std::string> v = kVariants;
  if (slip == "0.20")
    for (const std::string& u : kUpgrades)
      for (const std::string& base : kVariants) v.push_back(base + "+" + u);
  return v;
}

json readJson(const fs::path& p) { return json::parse(slurp(p)); }

// The mean marker error d of `variant` in a runs file.
double meanD(const json& session, const std::string& variant) {
  for (const json& run : session["runs"])
    if (run["variant"] == variant) return run["mean_d_m"].get<double>();
  ADD_FAILURE() << "no run " << variant;
  return NAN;
}

TEST(CliStudy, SmallGridRunsResumesRecomputesOnlyWhatIsMissingAndReportsFailedRuns) {
  const fs::path dir = scratch("study") / "out";
  CommandRun r = tilam("study --out " + quoted(dir) + " " + kGrid);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reused 0 of 4 sessions"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("slip 0.03 relief 1 constant seed 1: tilam "), std::string::npos) << r.err;

  // One runs file per session, with every variant.
  std::vector<std::string> files;
  for (const char* slip : {"0.03", "0.20"})
    for (int seed : {1, 2})
      files.push_back(std::string("slip") + slip + "-relief1-constant-seed" + std::to_string(seed) + ".json");
  std::map<std::string, json> sessions;
  for (const std::string& f : files) {
    ASSERT_TRUE(fs::exists(dir / "runs" / f)) << f;
    const json j = readJson(dir / "runs" / f);
    const std::vector<std::string> expected = variantsAt(f.substr(4, 4));
    ASSERT_EQ(j["runs"].size(), expected.size()) << f;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      const json& run = j["runs"][i];
      EXPECT_EQ(run["variant"], expected[i]);
      EXPECT_FALSE(run["failed"].get<bool>()) << run.dump();
      EXPECT_GT(run["mean_d_m"].get<double>(), 0.0);
      EXPECT_GE(run["max_d_m"].get<double>(), run["mean_d_m"].get<double>());
      EXPECT_GT(run["ate_rmse_m"].get<double>(), 0.0);
      EXPECT_GE(run["icp_matches"].get<int>(), run["icp_accepted"].get<int>());
    }
    EXPECT_EQ(j["condition"]["slip_model"], "constant");
    EXPECT_DOUBLE_EQ(j["condition"]["relief"].get<double>(), 1.0);
    sessions[f] = j;
  }
  // The tilt states change TILAM's runs only: the others' +tilt are their base variants' runs, not run again.
  for (const json& run : sessions[files[1]]["runs"]) {
    const std::string v = run["variant"];
    if (v.size() < 5 || v.compare(v.size() - 5, 5, "+tilt") != 0) continue;
    const std::string base = v.substr(0, v.size() - 5);
    if (base == "tilam") {
      EXPECT_FALSE(run.contains("same_as")) << run.dump();
    } else {
      EXPECT_EQ(run.value("same_as", ""), base) << run.dump();
      EXPECT_EQ(run["mean_d_m"].get<double>(), meanD(sessions[files[1]], base)) << v;
    }
  }
  // TILAM runs ICP at the scans about 6 m apart: 2 matches on the paper path.
  EXPECT_EQ(sessions[files[0]]["runs"][0]["icp_matches"].get<int>(), 2);

  // study.json: the ratio is TILAM's mean over the baseline's mean, recomputed from the runs files.
  const json s = readJson(dir / "study.json");
  EXPECT_EQ(s["sessions"]["total"].get<int>(), 4);
  EXPECT_EQ(s["sessions"]["reused"].get<int>(), 0);
  ASSERT_EQ(s["cells"].size(), 2U);
  const std::string md = slurp(dir / "study.md");
  // The upgrades' section: each upgrade against its base, on the one upgrade cell.
  EXPECT_NE(md.find("## Estimator upgrades"), std::string::npos) << md;
  for (const std::string& u : kUpgrades)
    EXPECT_NE(md.find("| tilam+" + u + " / tilam |"), std::string::npos) << u << "\n" << md;
  EXPECT_NE(md.find("| constant | 1 | 0.20 |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| constant | 1 | 0.03 |"), std::string::npos) << md;
  for (std::size_t c = 0; c < 2; ++c) {
    const json& cell = s["cells"][c];
    const std::string slip = c == 0 ? "0.03" : "0.20";
    EXPECT_NEAR(cell["slip"].get<double>(), std::stod(slip), 1e-12);
    const json& seed1 = sessions["slip" + slip + "-relief1-constant-seed1.json"];
    const json& seed2 = sessions["slip" + slip + "-relief1-constant-seed2.json"];
    for (const std::string& v : kVariants) {
      const json& per_seed = cell["variants"][v]["mean_d_m"]["per_seed"];
      EXPECT_DOUBLE_EQ(per_seed[0].get<double>(), meanD(seed1, v));
      EXPECT_DOUBLE_EQ(per_seed[1].get<double>(), meanD(seed2, v));
    }
    for (const std::string& b : kBaselines) {
      const auto it = std::find_if(cell["comparisons"].begin(), cell["comparisons"].end(),
                                   [&](const json& x) { return x["variant"] == "tilam" && x["baseline"] == b; });
      ASSERT_NE(it, cell["comparisons"].end()) << b;
      const double t1 = meanD(seed1, "tilam"), t2 = meanD(seed2, "tilam");
      const double b1 = meanD(seed1, b), b2 = meanD(seed2, b);
      const double ratio = ((t1 + t2) / 2) / ((b1 + b2) / 2);
      EXPECT_NEAR((*it)["ratio"].get<double>(), ratio, 1e-12) << b;
      const double d1 = t1 - b1, d2 = t2 - b2, mean_diff = (d1 + d2) / 2;
      const double spread = std::abs(d1 - d2) / std::sqrt(2.0);  // sample sd of two values
      EXPECT_NEAR((*it)["spread_m"].get<double>(), spread, 1e-12) << b;
      EXPECT_EQ((*it)["worse_beyond_spread"].get<bool>(), mean_diff > spread) << b;
      EXPECT_EQ((*it)["better_beyond_spread"].get<bool>(), mean_diff < -spread) << b;
      // study.md shows the same ratio.
      char text[32];
      std::snprintf(text, sizeof text, "%.2f", ratio);
      EXPECT_NE(md.find(text), std::string::npos) << b << " " << text;
    }
  }
  EXPECT_NE(md.find("### TILAM / icp-slam: mean error ratio (± spread)"), std::string::npos);
  EXPECT_NE(md.find("beats icp-slam"), std::string::npos);
  EXPECT_NE(md.find("worse than tilam-no-terrain-update by more than the spread"), std::string::npos);

  // Heat maps: one per baseline, of the documented size, many colours.
  for (const std::string& b : kBaselines) {
    const std::optional<tilam::test::RgbImage> png = tilam::test::readPngRgb(dir / ("heatmap-" + b + "-constant.png"));
    ASSERT_TRUE(png) << b;
    EXPECT_EQ(png->width, tilam::heatmapWidth(2));
    EXPECT_EQ(png->height, tilam::heatmapHeight(1));
    EXPECT_GT(png->distinctColours(), 20U) << b;
  }

  // Again: every session is reused.
  r = tilam("study --out " + quoted(dir) + " " + kGrid);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reused 4 of 4 sessions"), std::string::npos) << r.err;
  EXPECT_EQ(readJson(dir / "study.json")["sessions"]["reused"].get<int>(), 4);

  // One file deleted and one made by another tilam: just those two are recomputed, to the same errors.
  fs::remove(dir / "runs" / files[1]);
  json other = sessions[files[2]];
  other["fingerprint"]["tilam_version"] = "0.0.0";
  { std::ofstream(dir / "runs" / files[2]) << other.dump(); }
  r = tilam("study --out " + quoted(dir) + " " + kGrid);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reused 2 of 4 sessions"), std::string::npos) << r.err;
  for (const std::size_t i : {std::size_t{1}, std::size_t{2}}) {
    const json again = readJson(dir / "runs" / files[i]);
    EXPECT_EQ(again["fingerprint"], sessions[files[i]]["fingerprint"]);
    for (const std::string& v : kVariants) EXPECT_DOUBLE_EQ(meanD(again, v), meanD(sessions[files[i]], v)) << v;
  }
  const json s3 = readJson(dir / "study.json");
  EXPECT_EQ(s3["sessions"]["reused"].get<int>(), 2);
  EXPECT_EQ(s3["cells"], s["cells"]);  // the same tables

  // A failed run (as a runs file records one): the tables leave it out, the study says so and exits 1.
  json failed = readJson(dir / "runs" / files[0]);
  for (json& run : failed["runs"])
    if (run["variant"] == "icp-slam") run = {{"variant", "icp-slam"}, {"failed", true}, {"error", "injected failure"}};
  { std::ofstream(dir / "runs" / files[0]) << failed.dump(); }
  r = tilam("study --out " + quoted(dir) + " " + kGrid);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("1 runs failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("injected failure"), std::string::npos) << r.err;
  const json s4 = readJson(dir / "study.json");
  EXPECT_EQ(s4["sessions"]["failed_runs"].get<int>(), 1);
  const json& cell = s4["cells"][0];
  EXPECT_TRUE(cell["variants"]["icp-slam"]["mean_d_m"]["per_seed"][0].is_null());
  for (const json& c : cell["comparisons"])
    if (c["baseline"] == "icp-slam") {
      EXPECT_EQ(c["n"].get<int>(), 1);
      EXPECT_TRUE(c["spread_m"].is_null());
      EXPECT_NEAR(c["ratio"].get<double>(), meanD(sessions[files[1]], "tilam") / meanD(sessions[files[1]], "icp-slam"),
                  1e-12);
    }
  EXPECT_TRUE(tilam::test::readPngRgb(dir / "heatmap-icp-slam-constant.png"));
}

TEST(CliStudy, BadOptionsExitTwoNamingTheOption) {
  const fs::path dir = scratch("bad") / "out";
  for (const auto& [args, option] :
       std::vector<std::pair<std::string, std::string>>{{"--slips -1", "--slips"},
                                                        {"--slips 0.03,0.9", "--slips"},
                                                        {"--seeds x", "--seeds"},
                                                        {"--seeds 5-1", "--seeds"},
                                                        {"--reliefs 1,x", "--reliefs"},
                                                        {"--slip-models sand", "--slip-models"}}) {
    const CommandRun r = tilam("study --out " + quoted(dir) + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE((r.out + r.err).find(option), std::string::npos) << args << "\n" << r.out << r.err;
  }
  EXPECT_FALSE(fs::exists(dir));
}

TEST(CliStudy, HelpExplainsTheGridVariantsOutputsAndResuming) {
  const CommandRun r = tilam("study --help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"--slips", "--reliefs", "--slip-models", "--seeds", "--jobs", "--force", "--upgrade-slips",
                        "tilam-no-terrain-update", "icp-slam", "odometry", "study.json", "study.md", "heatmap-",
                        "runs/", "Resuming", "fingerprint"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST(CliStudy, HeatMapsWithoutAFontAreDrawnWithoutTextAndSaySo) {
  const fs::path dir = scratch("nofont") / "out";
  const CommandRun r = tilam("study --out " + quoted(dir) +
                             " --slips 0.03 --reliefs 1 --slip-models constant --seeds 1 --font /nonexistent.ttf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("without text"), std::string::npos) << r.err;
  EXPECT_TRUE(tilam::test::readPngRgb(dir / "heatmap-icp-slam-constant.png"));
}

}  // namespace

// tilam bench ground: the scan method (classifyGround, single-threaded by design) and the map method
// (classifyGroundInMap) on SemanticKITTI frame 000000 (124,668 points, true labels), a simulated paper-scenario
// scan (the ray caster's labels, at the true pose), the merged map of that session's six scans (each at its
// true pose, with its labels) and a synthetic wavy map (10 M points, x, y uniform in +-100 m,
// z = 0.05 x + 0.3 sin(y / 7), all ground), with the scan/map detector and, on the scans, a bare height
// threshold timed in the same run for reference. Medians over repeated runs in one process.
#include "cli/bench/ground_bench.h"
#include "cli/bench/timing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/console.h"
#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/ground/ground_split.h"
#include "tilam/core/ground/map_ground.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"

namespace tilam::cli::bench {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::string data_dir = defaultTestDataDir();
  int repeats = 21;
  int map_repeats = 5;
  std::size_t map_points = 10'000'000;
  std::string json_out;
};

// One cloud in a z-up frame, with its true labels; for the scan method the sensor and the ground seed (a
// map: the first scan's, or the origin with the estimated height).
struct GroundCase {
  std::string name;
  PointCloud cloud;
  Eigen::Vector3d sensor = Eigen::Vector3d::Zero();
  Eigen::Vector3d seed = Eigen::Vector3d::Zero();
  double height_threshold_m = 0.0;  // the baseline (scans only): ground iff z < seed.z + this
  bool map = false;                 // a map: no height-threshold baseline, fewer repeats
};

// SemanticKITTI ground classes (Patchwork++'s convention); unlabeled 0, outlier 1 and vegetation 70 unscored.
PointLabel kittiTruth(std::uint32_t label) {
  const std::uint32_t c = label & 0xffffu;
  if (c == 0 || c == 1 || c == 70) return PointLabel::Unknown;
  const bool ground = c == 40 || c == 44 || c == 48 || c == 49 || c == 60 || c == 72;
  return ground ? PointLabel::Ground : PointLabel::NonGround;
}

Result<GroundCase> kittiCase(const fs::path& data) {
  const fs::path dir = data / "kitti00-semantickitti-6frames";
  const fs::path bin = dir / "000000.bin", label_file = dir / "000000.label";
  CloudReadOptions options;
  options.skip_non_finite = false;  // one label per record: the clouds must stay aligned
  Result<LoadedCloud> loaded = readPointCloud(bin, options);
  if (!loaded) return loaded.error();
  std::ifstream in(label_file, std::ios::binary);
  if (!in) return Error(label_file.string() + ": cannot open");
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  GroundCase c{"kitti_000000", std::move(loaded->cloud), Eigen::Vector3d::Zero(), {0.0, 0.0, -1.73}, 0.25};
  if (bytes.size() != 4 * c.cloud.size())
    return Error(label_file.string() + ": " + std::to_string(bytes.size()) + " bytes, expected 4 per point of " +
                 bin.string() + " (" + std::to_string(4 * c.cloud.size()) + ")");
  c.cloud.label.resize(c.cloud.size());
  for (std::size_t i = 0; i < c.cloud.size(); ++i) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + 4 * i, 4);
    c.cloud.label[i] = kittiTruth(v);
  }
  return c;
}

// The first scan of the paper scenario (seed 1) at its true pose, and the merged map of all six scans.
Result<std::vector<GroundCase>> simulatedCases() {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", 1);
  if (!config) return config.error();
  Result<Session> session = sim::simulate(*config);
  if (!session) return session.error();
  std::vector<GroundCase> cases;
  GroundCase merged{"sim_paper_seed1_merged_map", {}, {}, {}, 0.0, true};
  for (std::size_t k = 0; k < session->scans.size(); ++k) {
    const std::optional<Eigen::Isometry3d> T_W_B = groundTruthScanPose(*session, k);
    if (!T_W_B) return Error("simulated session: no ground-truth pose for scan " + std::to_string(k));
    const Eigen::Isometry3d T_W_L = *T_W_B * session->manifest.robot.T_B_L;
    PointCloud scan_W = transformed(session->scans[k].cloud_L, T_W_L);
    if (k == 0) {
      cases.push_back({"sim_paper_seed1_scan0", scan_W, T_W_L.translation(), T_W_B->translation(), 0.25, false});
      merged.sensor = T_W_L.translation();
      merged.seed = T_W_B->translation();
    }
    merged.cloud.points.insert(merged.cloud.points.end(), scan_W.points.begin(), scan_W.points.end());
    merged.cloud.label.insert(merged.cloud.label.end(), scan_W.label.begin(), scan_W.label.end());
  }
  cases.push_back(std::move(merged));
  return cases;
}

// The synthetic wavy map (the same generator as tests/core/ground_map_test.cpp), all ground; the scan
// method gets what the inspector used to assume: a sensor at the origin, its height estimated.
Result<GroundCase> syntheticMapCase(std::size_t n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  GroundCase c{"synthetic_map_" + std::to_string(n), {}, {}, {}, 0.0, true};
  c.cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    c.cloud.points.emplace_back(x, y, 0.05 * x + 0.3 * std::sin(y / 7.0));
  }
  c.cloud.label.assign(n, PointLabel::Ground);
  Result<double> height = estimateSensorHeight(c.cloud);
  if (!height) return height.error().withContext(c.name);
  c.seed = Eigen::Vector3d(0.0, 0.0, -*height);
  return c;
}

nlohmann::ordered_json methodJson(const char* method, const Timing& t, std::size_t points, const GroundScore& s) {
  return {{"method", method},
          {"median_s", t.median_s},
          {"min_s", t.min_s},
          {"max_s", t.max_s},
          {"points_per_s", static_cast<double>(points) / t.median_s},
          {"precision", s.precision},
          {"recall", s.recall},
          {"f1", s.f1},
          {"scored", s.scored}};
}

void printMethod(const char* method, const Timing& t, std::size_t points, const GroundScore& s) {
  std::cout << "  " << std::left << std::setw(18) << method << std::right << std::fixed << std::setprecision(2)
            << t.median_s * 1e3 << " ms (min " << t.min_s * 1e3 << ", max " << t.max_s * 1e3 << "), "
            << std::setprecision(1) << static_cast<double>(points) / t.median_s / 1e6 << " Mpoints/s, precision "
            << std::setprecision(4) << s.precision << ", recall " << s.recall << "\n";
}

int runBench(const Options& o) {
  std::vector<GroundCase> cases;
  Result<GroundCase> k = kittiCase(o.data_dir);
  if (!k) return fail(missingTestData(k.message()));
  cases.push_back(std::move(*k));
  Result<std::vector<GroundCase>> simulated = simulatedCases();
  if (!simulated) return fail(simulated.message());
  for (GroundCase& c : *simulated) cases.push_back(std::move(c));
  Result<GroundCase> synthetic = syntheticMapCase(o.map_points);
  if (!synthetic) return fail(synthetic.message());
  cases.push_back(std::move(*synthetic));

  const GroundFilterSettings settings;
  const MapGroundSettings map_settings;
  const CloudKindSettings detector;
  nlohmann::ordered_json all = nlohmann::json::array();
  std::cout << "ground separation on one thread, median of " << o.repeats << " runs (maps: " << o.map_repeats << ")\n";
  for (const GroundCase& c : cases) {
    const int repeats = c.map ? o.map_repeats : o.repeats;
    std::cout << c.name << ": " << c.cloud.size() << " points\n";
    // The detector, in the cloud's own frame around the scan method's sensor (what a file of it would hold).
    const PointCloud around_sensor = transformed(c.cloud, Eigen::Translation3d(-c.sensor));
    CloudKindEvidence evidence;
    bool failed = false;
    const Timing td = timeRepeated(repeats, [&] {
      Result<CloudKindEvidence> r = detectCloudKind(around_sensor, detector);
      if (r) evidence = *r;
      failed = !r;
    });
    if (failed) return fail(c.name + ": the detector failed");
    std::cout << "  detector          " << std::fixed << std::setprecision(2) << td.median_s * 1e3
              << " ms: " << toString(evidence.kind) << ", " << std::setprecision(1) << 100.0 * evidence.behind_fraction
              << " % of the points behind nearer ones\n";

    std::vector<PointLabel> labels;
    const Timing t = timeRepeated(repeats, [&] {
      Result<std::vector<PointLabel>> r = classifyGround(c.cloud, c.sensor, c.seed, settings);
      if (r) labels = std::move(*r);
      failed = !r;
    });
    if (failed) return fail(c.name + ": the ground filter failed");
    const GroundScore ours = scoreGround(labels, c.cloud.label);
    printMethod("tilam-ground", t, c.cloud.size(), ours);

    std::vector<PointLabel> map_labels;
    std::string map_error;
    const Timing tm = timeRepeated(repeats, [&] {
      Result<std::vector<PointLabel>> r = classifyGroundInMap(c.cloud, map_settings);
      if (r)
        map_labels = std::move(*r);
      else
        map_error = r.message();
    });
    if (!map_error.empty()) return fail(c.name + ": the map ground filter failed: " + map_error);
    const GroundScore map_score = scoreGround(map_labels, c.cloud.label);
    printMethod("tilam-ground-map", tm, c.cloud.size(), map_score);

    nlohmann::ordered_json methods = {methodJson("tilam-ground", t, c.cloud.size(), ours),
                                      methodJson("tilam-ground-map", tm, c.cloud.size(), map_score)};
    if (!c.map) {
      std::vector<PointLabel> threshold(c.cloud.size());
      const double limit_z = c.seed.z() + c.height_threshold_m;
      const Timing tb = timeRepeated(repeats, [&] {
        for (std::size_t i = 0; i < c.cloud.size(); ++i)
          threshold[i] = c.cloud.points[i].z() < limit_z ? PointLabel::Ground : PointLabel::NonGround;
      });
      const GroundScore base = scoreGround(threshold, c.cloud.label);
      printMethod("height-threshold", tb, c.cloud.size(), base);
      nlohmann::ordered_json baseline = methodJson("height-threshold", tb, c.cloud.size(), base);
      baseline["threshold_above_seed_m"] = c.height_threshold_m;
      methods.push_back(baseline);
    }
    all.push_back({{"name", c.name},
                   {"kind", c.map ? "map" : "scan"},
                   {"points", c.cloud.size()},
                   {"repeats", repeats},
                   {"detected",
                    {{"kind", toString(evidence.kind)},
                     {"behind_fraction", evidence.behind_fraction},
                     {"median_s", td.median_s},
                     {"min_s", td.min_s},
                     {"max_s", td.max_s}}},
                   {"methods", methods}});
  }

  if (!o.json_out.empty()) {
    nlohmann::ordered_json doc{{"bench", "ground"},
                               {"threads", 1},
                               {"settings",
                                {{"limit_dz_m", settings.limit_dz_m},
                                 {"limit_slope", settings.limit_slope},
                                 {"min_run_m", settings.min_run_m},
                                 {"gradient_run_m", settings.gradient_run_m},
                                 {"pseudo_line_bin_deg", settings.pseudo_line_bin_deg},
                                 {"map_cell_size_m", map_settings.cell_size_m},
                                 {"map_max_object_size_m", map_settings.max_object_size_m},
                                 {"map_limit_slope", map_settings.limit_slope},
                                 {"map_limit_dz_m", map_settings.limit_dz_m}}},
                               {"cases", all}};
    if (Status st = writeFileAtomically(o.json_out, doc.dump(2) + "\n"); !st) return fail(st.message());
  }
  return kExitOk;
}

}  // namespace

void addGroundBench(CLI::App& bench, int& exit_code) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = bench.add_subcommand(
      "ground",
      "Time the ground split (one thread; the scan method, the map method and the scan/map detector) on\n"
      "SemanticKITTI frame 000000, a simulated paper-scenario scan, the merged map of that session's scans and\n"
      "a synthetic 200 m x 200 m wavy map (z = 0.05 x + 0.3 sin(y / 7), all ground), with precision and\n"
      "recall against the true labels and, on the scans, a bare height threshold for reference.\n"
      "SemanticKITTI comes from the real test data (--data; README \"Test data\").");
  cmd->add_option("--data", o->data_dir, testDataOptionHelp())->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "Timed runs per case (the median is reported)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--map-repeats", o->map_repeats, "Timed runs per map case")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--map-points", o->map_points, "Points of the synthetic map (its extent stays 200 m x 200 m)")
      ->check(CLI::Range(std::size_t{1000}, std::size_t{100'000'000}))
      ->capture_default_str();
  cmd->add_option("--json", o->json_out, "Write the results as JSON to this file");
  cmd->callback([o, &exit_code] { exit_code = runBench(*o); });
}

}  // namespace tilam::cli::bench

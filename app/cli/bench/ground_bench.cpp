// tilam bench ground: classifyGround (single-threaded by design) on SemanticKITTI frame 000000 (124,668 points,
// true labels) and on a simulated paper-scenario scan (the ray caster's labels, at the true pose), with a bare
// height threshold timed in the same run for reference. Medians over repeated runs in one process.
#include "cli/bench/ground_bench.h"
#include "cli/bench/timing.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/console.h"
#include "tilam/core/ground/ground_filter.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"

namespace tilam::cli::bench {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::string data_dir = "tests/data";
  int repeats = 21;
  std::string json_out;
};

// One cloud in a z-up frame, with its true labels.
struct GroundCase {
  std::string name;
  PointCloud cloud;
  Eigen::Vector3d sensor = Eigen::Vector3d::Zero();
  Eigen::Vector3d seed = Eigen::Vector3d::Zero();
  double height_threshold_m = 0.0;  // the baseline: ground iff z < seed.z + this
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

Result<GroundCase> simulatedCase() {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", 1);
  if (!config) return config.error();
  config->scan_spacing_m = 1000.0;  // the first scan only
  Result<Session> session = sim::simulate(*config);
  if (!session) return session.error();
  const std::optional<Eigen::Isometry3d> T_W_B = groundTruthScanPose(*session, 0);
  if (!T_W_B) return Error("simulated session: no ground-truth pose for scan 0");
  const Eigen::Isometry3d T_W_L = *T_W_B * session->manifest.robot.T_B_L;
  return GroundCase{"sim_paper_seed1_scan0", transformed(session->scans[0].cloud_L, T_W_L), T_W_L.translation(),
                    T_W_B->translation(), 0.25};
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
  if (!k) return fail(k.message() + " (--data names a TILAM checkout's tests/data)");
  cases.push_back(std::move(*k));
  Result<GroundCase> s = simulatedCase();
  if (!s) return fail(s.message());
  cases.push_back(std::move(*s));

  const GroundFilterSettings settings;
  nlohmann::ordered_json all = nlohmann::json::array();
  std::cout << "ground separation on one thread, median of " << o.repeats << " runs\n";
  for (const GroundCase& c : cases) {
    std::cout << c.name << ": " << c.cloud.size() << " points\n";
    std::vector<PointLabel> labels;
    bool failed = false;
    const Timing t = timeRepeated(o.repeats, [&] {
      Result<std::vector<PointLabel>> r = classifyGround(c.cloud, c.sensor, c.seed, settings);
      if (r) labels = std::move(*r);
      failed = !r;
    });
    if (failed) return fail(c.name + ": the ground filter failed");
    const GroundScore ours = scoreGround(labels, c.cloud.label);
    printMethod("tilam-ground", t, c.cloud.size(), ours);

    std::vector<PointLabel> threshold(c.cloud.size());
    const double limit_z = c.seed.z() + c.height_threshold_m;
    const Timing tb = timeRepeated(o.repeats, [&] {
      for (std::size_t i = 0; i < c.cloud.size(); ++i)
        threshold[i] = c.cloud.points[i].z() < limit_z ? PointLabel::Ground : PointLabel::NonGround;
    });
    const GroundScore base = scoreGround(threshold, c.cloud.label);
    printMethod("height-threshold", tb, c.cloud.size(), base);

    nlohmann::ordered_json baseline = methodJson("height-threshold", tb, c.cloud.size(), base);
    baseline["threshold_above_seed_m"] = c.height_threshold_m;
    all.push_back({{"name", c.name},
                   {"points", c.cloud.size()},
                   {"repeats", o.repeats},
                   {"methods", {methodJson("tilam-ground", t, c.cloud.size(), ours), baseline}}});
  }

  if (!o.json_out.empty()) {
    nlohmann::ordered_json doc{{"bench", "ground"},
                               {"threads", 1},
                               {"settings",
                                {{"limit_dz_m", settings.limit_dz_m},
                                 {"limit_slope", settings.limit_slope},
                                 {"min_run_m", settings.min_run_m},
                                 {"gradient_run_m", settings.gradient_run_m},
                                 {"pseudo_line_bin_deg", settings.pseudo_line_bin_deg}}},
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
      "Time the ground filter (one thread) on SemanticKITTI frame 000000 and on a simulated paper-scenario scan,\n"
      "with precision and recall against the true labels and a bare height threshold for reference.");
  cmd->add_option("--data", o->data_dir,
                  "The real data: a TILAM checkout's tests/data (the default is relative to the working directory)")
      ->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "Timed runs per case (the median is reported)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--json", o->json_out, "Write the results as JSON to this file");
  cmd->callback([o, &exit_code] { exit_code = runBench(*o); });
}

}  // namespace tilam::cli::bench

// tilam bench: performance measurements with JSON output. Timings are medians over repeated runs in one
// process; compare numbers from the same run only (the machines are shared and noisy).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/bench/ground_bench.h"
#include "cli/bench/peers.h"
#include "cli/bench/timing.h"
#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"

namespace tilam::cli {
namespace {

struct BenchSimulateOptions {
  std::string scenario = "paper";
  std::uint64_t seed = 1;
  int repeats = 7;
  std::string json_out;
};

int runBenchSimulate(const BenchSimulateOptions& options) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig(options.scenario, options.seed);
  if (!config) return fail("--scenario: " + config.message());
  Result<sim::Simulator> simulator = sim::Simulator::create(*config);
  if (!simulator) return fail(simulator.message());

  const sim::Simulator& s = *simulator;
  const Eigen::Isometry3d T_W_L = s.truePose(s.scanTimes().front()) * config->robot.T_B_L;
  const sim::LaserReturnModel model{config->laser_dropout_probability, config->laser_intensity_noise};
  // The scenario's laser, and the LMS200's finest fan resolution (0.25 deg) for a denser scan.
  LaserSensor dense = config->laser;
  dense.beam_step_deg = 0.25;
  const std::pair<const char*, LaserSensor> lasers[] = {{"scenario", config->laser}, {"beam_step_0.25deg", dense}};

  nlohmann::ordered_json cases = nlohmann::json::array();
  const int all_threads = tbb::info::default_concurrency();
  std::cout << "ray casting one LMS200 turntable scan, scenario " << options.scenario << ", median of "
            << options.repeats << " runs\n";
  for (const auto& [laser_name, laser] : lasers) {
    const long rays = static_cast<long>(sim::turntableLineCount(laser)) * sim::beamCount(laser);
    for (int threads : {all_threads, 1}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
      std::size_t points = 0;
      const Timing t = timeRepeated(options.repeats, [&] {
        points = sim::simulateScan(s.world(), laser, model, T_W_L, config->seed, 0).cloud_L.size();
      });
      std::cout << "  " << laser_name << ", " << rays << " rays, threads " << threads << ": " << t.median_s * 1e3
                << " ms (min " << t.min_s * 1e3 << ", max " << t.max_s * 1e3 << "), "
                << static_cast<long>(static_cast<double>(rays) / t.median_s) << " rays/s, " << points << " returns\n";
      cases.push_back({{"name", "simulate_scan"},
                       {"laser", laser_name},
                       {"threads", threads},
                       {"rays", rays},
                       {"returns", points},
                       {"repeats", options.repeats},
                       {"median_s", t.median_s},
                       {"min_s", t.min_s},
                       {"max_s", t.max_s},
                       {"rays_per_s", static_cast<double>(rays) / t.median_s}});
    }
  }

  if (!options.json_out.empty()) {
    nlohmann::ordered_json doc{{"bench", "simulate"},
                               {"scenario", options.scenario},
                               {"seed", options.seed},
                               {"hardware_concurrency", all_threads},
                               {"cases", cases}};
    if (Status st = writeFileAtomically(options.json_out, doc.dump(2) + "\n"); !st) return fail(st.message());
  }
  return kExitOk;
}

}  // namespace

void addBenchCommand(CLI::App& app, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Performance benchmarks (JSON with --json); see each one's --help");
  bench->require_subcommand(1);

  auto options = std::make_shared<BenchSimulateOptions>();
  CLI::App* cmd = bench->add_subcommand(
      "simulate", "Time the simulator's ray casting of one full turntable scan, on all cores and on one");
  cmd->add_option("--scenario", options->scenario, "Simulator scenario")->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed of the world")->capture_default_str();
  cmd->add_option("--repeats", options->repeats, "Timed runs per case (the median is reported)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--json", options->json_out, "Write the results as JSON to this file");
  cmd->callback([options, &exit_code] { exit_code = runBenchSimulate(*options); });

  bench::addRegistrationBench(*bench, exit_code);
  bench::addGroundBench(*bench, exit_code);
  bench::addStartupBench(*bench, exit_code);
}

}  // namespace tilam::cli

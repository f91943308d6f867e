// tilam simulate: a virtual robot run written as a session directory.
#include <cstdint>
#include <iostream>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/core/format.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/session_store.h"

namespace tilam::cli {
namespace {

struct SimulateOptions {
  std::string scenario = "paper";
  std::uint64_t seed = 1;
  std::string out;
  std::optional<double> scan_spacing_m;
  std::optional<double> noise_scale;
  std::optional<double> slip;
  std::optional<double> relief;
  std::string slip_model = "constant";
  bool force = false;
};

int runSimulate(const SimulateOptions& options) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig(options.scenario, options.seed);
  if (!config) return fail("--scenario: " + config.message());
  if (options.scan_spacing_m) config->scan_spacing_m = *options.scan_spacing_m;
  if (options.noise_scale) config->noise_scale = *options.noise_scale;
  if (options.slip) config->odometry.slip_fraction = *options.slip;
  if (options.relief) config->world.relief = *options.relief;
  if (Status s = sim::fromString(options.slip_model, config->slip_model); !s)
    return fail("--slip-model: " + s.message());
  if (Status s = config->validate(); !s) return fail(s.message());

  Result<Session> session = [&] {
    ProgressBar bar("simulate");
    return sim::simulate(*config, bar.callback());
  }();
  if (!session) return fail(session.message());

  SessionWriteOptions write_options;
  write_options.overwrite = options.force;
  {
    ProgressBar bar("write");
    if (Status s = writeSession(options.out, *session, write_options, bar.callback()); !s) return fail(s.message());
  }

  std::size_t points = 0;
  for (const Scan& scan : session->scans) points += scan.cloud_L.size();
  std::cout << "wrote " << options.out << ": scenario " << options.scenario << ", seed " << options.seed << ", slip "
            << formatFixed(100.0 * session->manifest.odometry.slip_fraction, 1) << " % " << options.slip_model
            << ", relief " << formatFixed(config->world.relief, 2) << ", " << session->scans.size() << " scans, "
            << points << " points, " << session->imu.size() << " IMU samples, " << session->markers.size()
            << " markers\n";
  return kExitOk;
}

}  // namespace

void addSimulateCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate a stop-scan-go run (hilly grass terrain with trees, LMS200 on a turntable, IMU, encoders)\n"
      "and write it as a session directory with ground truth. The same seed gives byte-identical output.");
  std::string names;
  for (const std::string& n : sim::scenarioNames()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("--scenario", options->scenario, "Scenario: " + names)->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed of every random choice (world, noise)")->capture_default_str();
  cmd->add_option("--out", options->out, "Session directory to create")->required();
  cmd->add_option("--scan-spacing", options->scan_spacing_m,
                  "Distance driven between two scans, metres (default: the scenario's)");
  cmd->add_option("--noise-scale", options->noise_scale, "Multiplies every sensor noise (0 = noise-free, default: 1)")
      ->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--slip", options->slip,
                  "Wheel slip of the encoders, 1 sigma as a fraction of the speed (a slowly varying Gauss-Markov\n"
                  "process; default: the scenario's 0.03)")
      ->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--relief", options->relief,
                  "Scale the hills' slopes and heights by K (1: the scenario's; the incline plane stays)")
      ->check(CLI::Range(0.0, 6.0));
  cmd->add_option("--slip-model", options->slip_model,
                  "constant: the slip above whatever the grade; slope: plus the slip the grade demands on soft\n"
                  "ground (Janosi-Hanamoto law; a 10 deg climb slips --slip, descents skid)")
      ->check(CLI::IsMember({"constant", "slope"}))
      ->capture_default_str();
  cmd->add_flag("--force", options->force, "Replace the output directory if it already holds a session");
  cmd->callback([options, &exit_code] { exit_code = runSimulate(*options); });
}

}  // namespace tilam::cli

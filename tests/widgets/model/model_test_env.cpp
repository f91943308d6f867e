#include "model_test_env.h"

#include <stdexcept>
#include <string>

#include <unistd.h>

#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/session_store.h"

namespace tilam::inspector_test {

namespace fs = std::filesystem;

std::shared_ptr<const Session> session() {
  static const std::shared_ptr<const Session> cached = [] {
    Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", 1);
    if (!config) throw std::runtime_error(config.message());
    config->laser.turntable_step_deg = 1.0;
    config->laser.beam_step_deg = 1.0;
    Result<Session> simulated = sim::simulate(*config);
    if (!simulated) throw std::runtime_error(simulated.message());
    return std::make_shared<const Session>(std::move(*simulated));
  }();
  return cached;
}

const inspector::InspectorDocument& document() {
  static const inspector::InspectorDocument cached = [] {
    inspector::InspectorDocument d;
    d.path = "paper-1";
    d.session = session();
    return d;
  }();
  return cached;
}

const inspector::MethodRuns& runs() {
  static const inspector::MethodRuns cached = [] {
    inspector::MethodRuns r;
    for (LocalizationMethod m :
         {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
      PipelineSettings settings;
      settings.method = m;
      Result<std::shared_ptr<const PipelineResult>> run = inspector::runMethod(document(), settings);
      if (!run) throw std::runtime_error(run.message());
      r[m] = *run;
    }
    return r;
  }();
  return cached;
}

const fs::path& sessionDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(TILAM_TEST_OUTPUT_DIR) / ("session-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d.parent_path());
    if (Status s = writeSession(d, *session()); !s) throw std::runtime_error(s.message());
    return d;
  }();
  return dir;
}

}  // namespace tilam::inspector_test

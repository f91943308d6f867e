#include "widgets_test_env.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include <QVTKOpenGLNativeWidget.h>
#include <unistd.h>
#include <QApplication>
#include <QSettings>
#include <QSurfaceFormat>

#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/session_store.h"

namespace tilam::widgets_test {

namespace fs = std::filesystem;

bool ensureApplication() {
  if (std::getenv("DISPLAY") == nullptr) return false;
  if (QApplication::instance() == nullptr) {
    QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
    static int argc = 1;
    static char name[] = "widgets_tests";
    static char* argv[] = {name, nullptr};
    new QApplication(argc, argv);  // lives to the end of the process
    QApplication::setOrganizationName(QStringLiteral("TILAM-tests"));
    QApplication::setApplicationName(QStringLiteral("widgets_tests"));
    const fs::path settings = fs::path(TILAM_TEST_OUTPUT_DIR) / ("settings-" + std::to_string(::getpid()));
    QSettings::setDefaultFormat(QSettings::IniFormat);
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, QString::fromStdString(settings.string()));
  }
  return true;
}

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

const widgets::InspectorDocument& document() {
  static const widgets::InspectorDocument cached = [] {
    widgets::InspectorDocument d;
    d.path = "paper-1";
    d.session = session();
    return d;
  }();
  return cached;
}

const widgets::MethodRuns& runs() {
  static const widgets::MethodRuns cached = [] {
    widgets::MethodRuns r;
    for (LocalizationMethod m :
         {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
      PipelineSettings settings;
      settings.method = m;
      Result<std::shared_ptr<const PipelineResult>> run = widgets::runMethod(document(), settings);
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

}  // namespace tilam::widgets_test

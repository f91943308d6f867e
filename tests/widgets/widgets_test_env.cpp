#include "widgets_test_env.h"

#include <cstdlib>
#include <filesystem>
#include <string>

#include <QVTKOpenGLNativeWidget.h>
#include <unistd.h>
#include <QApplication>
#include <QSettings>
#include <QSurfaceFormat>

namespace tilam::widgets_test {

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
    const std::filesystem::path settings =
        std::filesystem::path(TILAM_TEST_OUTPUT_DIR) / ("settings-" + std::to_string(::getpid()));
    QSettings::setDefaultFormat(QSettings::IniFormat);
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, QString::fromStdString(settings.string()));
  }
  return true;
}

}  // namespace tilam::widgets_test

// tilam-inspector: the TILAM desktop application.
//   tilam-inspector [SESSION]                                   opens the window (on SESSION if given)
//   tilam-inspector SESSION --screenshot OUT.png [--size WxH]   renders the view to PNG and exits
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <regex>
#include <string>

#include <QVTKOpenGLNativeWidget.h>
#include <CLI/CLI.hpp>
#include <QApplication>
#include <QSurfaceFormat>

#include "tilam/app/version.h"
#include "tilam/widgets/cloud_view.h"
#include "tilam/widgets/main_window.h"

namespace {

int fail(const std::string& message) {
  std::cerr << "tilam-inspector: " << message << '\n';
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"tilam-inspector: review TILAM sessions in 3D (scans, ground split, trajectories, map).",
               "tilam-inspector"};
  cli.set_version_flag("--version", std::string("tilam-inspector ") + TILAM_VERSION);
  std::string session, screenshot, size = "1280x800";
  cli.add_option("SESSION", session, "Session directory to open");
  cli.add_option("--screenshot", screenshot,
                 "Render the view to this PNG file and exit (needs an X display; "
                 "use xvfb-run on a headless machine)");
  cli.add_option("--size", size, "Size of the rendered view, WIDTHxHEIGHT pixels")->capture_default_str();
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }
  std::smatch m;
  const std::regex size_pattern("([1-9][0-9]{1,4})x([1-9][0-9]{1,4})");
  if (!std::regex_match(size, m, size_pattern))
    return (std::cerr << "--size: expected WIDTHxHEIGHT, got '" << size << "'\n", 2);
  const int width = std::stoi(m[1]), height = std::stoi(m[2]);
  if (!screenshot.empty() && session.empty()) return (std::cerr << "--screenshot needs a SESSION\n", 2);
  if (std::getenv("DISPLAY") == nullptr && std::getenv("WAYLAND_DISPLAY") == nullptr)
    return fail("no display: set DISPLAY, or run under xvfb-run -a -s \"-screen 0 1280x1024x24\"");

  // Before QApplication: the VTK widget needs its OpenGL format as the default.
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("tilam-inspector"));
  QApplication::setOrganizationName(QStringLiteral("TILAM"));
  QApplication::setApplicationVersion(QStringLiteral(TILAM_VERSION));

  tilam::widgets::MainWindow window;
  if (!screenshot.empty())
    window.cloudView()->setFixedSize(width, height);
  else
    window.resize(width, height);
  window.show();
  if (!session.empty()) {
    if (tilam::Status s = window.openSession(session); !s) return fail(s.message());
  }
  if (screenshot.empty()) return QApplication::exec();

  QApplication::processEvents();
  if (tilam::Status s = window.cloudView()->saveScreenshot(screenshot); !s) return fail(s.message());
  std::cout << "wrote " << screenshot << " (" << width << "x" << height << ")\n";
  return 0;
}

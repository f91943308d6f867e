// tilam-inspector: the TILAM desktop application.
//   tilam-inspector [PATH]                                         opens the window (on PATH if given)
//   tilam-inspector PATH --view V [--scan N] [--method M] [--terrain-color C] --screenshot OUT.png [--size WxH]
//                                                                  renders one view to PNG and exits
//   tilam-inspector --connect HOST:PORT [--token T]                watches a robot live (tilam-robot)
#include <cstdlib>
#include <iostream>
#include <regex>
#include <string>
#include <string_view>

#include <QVTKOpenGLNativeWidget.h>
#include <CLI/CLI.hpp>
#include <QApplication>
#include <QBuffer>
#include <QByteArray>
#include <QEventLoop>
#include <QSurfaceFormat>
#include <QTimer>

#include "inspector/render_bench.h"
#include "inspector/timed_application.h"
#include "tilam/app/version.h"
#include "tilam/inspector/live_model.h"
#include "tilam/inspector/scenes.h"
#include "tilam/io/atomic_file.h"
#include "tilam/live/endpoint.h"
#include "tilam/widgets/live_controller.h"
#include "tilam/widgets/main_window.h"
#include "tilam/widgets/profile_chart.h"
#include "tilam/widgets/scene_builder.h"
#include "tilam/widgets/scene_view.h"

namespace {

using namespace tilam;
using namespace tilam::inspector;
using namespace tilam::widgets;

int fail(const std::string& message) {
  std::cerr << "tilam-inspector: " << message << '\n';
  return 1;
}

struct Options {
  std::string path, view = "map", method = "tilam", terrain = "surface", terrain_color = "slope", color, camera,
                    screenshot, size = "1280x800";
  int scan = -1;
  std::string window_screenshot;
  std::string connect, token;
  double live_timeout_s = 600.0;
  std::string bench, bench_json, bench_out;
  std::size_t bench_points = 10'000'000;
  double robot_speed = 10.0;
};

// Renders one view of PATH to the screenshot file.
int renderView(const Options& o, ViewRequest request, const PipelineSettings& base, int width, int height) {
  Result<InspectorDocument> document = openDocument(o.path);
  if (!document) return fail(document.message());
  PipelineSettings settings = base;
  MethodRuns runs;
  for (LocalizationMethod m : methodsForView(*document, request)) {
    settings.method = m;
    Result<std::shared_ptr<const PipelineResult>> run = runMethod(*document, settings, {});
    if (!run) return fail(run.message());
    runs[m] = *run;
  }
  settings.method = request.method;
  Result<std::vector<Scene>> scenes = buildView(*document, runs, request, settings);
  if (!scenes) return fail(scenes.message());
  if (const std::optional<CameraPreset> camera = cameraPresetFromString(o.camera)) scenes->front().camera = *camera;
  if (Status s = renderScenesToPng(std::move(*scenes), width, height, o.screenshot); !s) return fail(s.message());
  std::cout << "wrote " << o.screenshot << " (" << toString(request.view) << " view of " << document->description
            << ", " << width << "x" << height << ")\n";
  return 0;
}

// Writes the window as PNG once its view is built (atomically).
int writeWindowPng(MainWindow& window, const std::string& png, const std::string& what) {
  while (window.sceneBuilder()->busy() || window.profileChart()->updating())
    QApplication::processEvents(QEventLoop::WaitForMoreEvents);
  // Built, and its rest frame drawn: a large cloud's first frame shows its coarsest points only.
  if (!window.sceneView()->waitUntilDrawn(120.0)) return fail(png + ": the view was not drawn within 120 s");
  QApplication::processEvents();
  // Encoded in memory, then written atomically: a failure leaves no partial file and an existing one intact.
  QByteArray bytes;
  QBuffer buffer(&bytes);
  if (!buffer.open(QIODevice::WriteOnly) || !window.grab().save(&buffer, "PNG"))
    return fail(png + ": cannot encode the window screenshot as PNG");
  if (Status s = writeFileAtomically(png, std::string_view(bytes.constData(), static_cast<std::size_t>(bytes.size())));
      !s)
    return fail(s.message());
  std::cout << "wrote " << png << " (" << what << ")\n";
  return 0;
}

// Opens `path` in `window`, waits for it to load, and writes the whole window as PNG (atomically).
int grabWindow(MainWindow& window, const std::string& path, const std::string& png) {
  QEventLoop loop;
  QObject::connect(&window, &MainWindow::documentOpened, &loop, &QEventLoop::quit);
  QObject::connect(&window, &MainWindow::errorShown, &loop, &QEventLoop::quit);
  window.openPath(QString::fromStdString(path));
  loop.exec();
  if (!window.lastError().isEmpty()) return fail(window.lastError().toStdString());
  return writeWindowPng(window, png, "the main window on " + path);
}

// Watches the robot until its run ends and the view shows the final state (at most timeout_s), then writes the
// window as PNG.
int grabLiveWindow(MainWindow& window, const live::LiveClientSettings& robot, double timeout_s,
                   const std::string& png) {
  QEventLoop loop;
  bool ended = false;
  QObject::connect(&window, &MainWindow::robotRunEnded, &loop, [&] { ended = true; });
  // The view of the final state: built from the picture as it was when the run ended (no message follows).
  QObject::connect(&window, &MainWindow::viewShown, &loop, [&] {
    if (ended && window.live()->shownRevision() == window.live()->snapshot().revision) loop.quit();
  });
  QObject::connect(&window, &MainWindow::errorShown, &loop, &QEventLoop::quit);
  QTimer::singleShot(static_cast<int>(1000.0 * timeout_s), &loop, &QEventLoop::quit);
  window.setOpenRecordingWhenRunEnds(false);
  window.connectToRobot(robot);
  loop.exec();
  if (!window.lastError().isEmpty()) return fail(window.lastError().toStdString());
  if (!ended)
    return fail("the robot's run did not end within " + std::to_string(static_cast<int>(timeout_s)) +
                " s (--live-timeout-s); the link: " + window.linkText().toStdString());
  const inspector::LiveSnapshot live = window.live()->snapshot();
  return writeWindowPng(window, png,
                        "the main window watching " + window.live()->url().toStdString() + ": run " +
                            live.status.state + ", map " + std::to_string(live.map_W ? live.map_W->size() : 0) +
                            " points, " + std::to_string(live.path_W.size()) + " path points");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "tilam-inspector: review TILAM sessions in 3D -- scans, ground split, terrain models, trajectories, ICP merges "
      "and the global map -- and export them.\n"
      "Without --screenshot it opens the window (on PATH if given). With --screenshot it renders one view of PATH "
      "to a PNG and exits: 0 on success, 1 with a message on any error, 2 on bad arguments. Rendering needs an X "
      "display; on a headless machine run it under xvfb-run -a -s \"-screen 0 1920x1200x24\".",
      "tilam-inspector"};
  cli.set_version_flag("--version", std::string("tilam-inspector ") + TILAM_VERSION);
  Options o;
  cli.add_option("PATH", o.path, "A session directory, or a cloud file (PCD, PLY, KITTI .bin, uos .3d, CSV/XYZ)");
  cli.add_option("--view", o.view,
                 "View to render: scan, ground (the ground split), terrain (the terrain model, --terrain-color), "
                 "trajectory (every method against the ground-truth markers, TILAM's +-1 sigma band), merge (ICP "
                 "before/after), map")
      ->capture_default_str();
  cli.add_option("--scan", o.scan, "Scan index for scan, ground, terrain and merge (default: the view's own)");
  cli.add_option("--method", o.method,
                 "Method whose run the terrain, merge and map views show: tilam, icp-slam, odometry")
      ->capture_default_str();
  cli.add_option("--terrain", o.terrain,
                 "Terrain model of the runs: surface (the fitted grid) or paper (the paper's triangles, eq. 6-9)")
      ->capture_default_str();
  cli.add_option("--terrain-color", o.terrain_color,
                 "Colours of the terrain view's model: slope (deg) or sigma (the predicted along-track 1-sigma of "
                 "one terrain constraint at the run's heading, docs/method.md Observability; log scale, grey where "
                 "the terrain tells nothing)")
      ->capture_default_str();
  cli.add_option("--color", o.color, "Point colours: class, height, intensity or scan (default: the view's own)");
  cli.add_option("--camera", o.camera, "Camera preset: 3/4, top, side or follow (default: the view's own)");
  cli.add_option("--screenshot", o.screenshot, "Render the view to this PNG file and exit");
  cli.add_option("--window-screenshot", o.window_screenshot,
                 "Open PATH in the main window (panels, tree, plot and view), wait until it is loaded, write the "
                 "window as PNG and exit");
  cli.add_option("--connect", o.connect,
                 "Watch a robot live: HOST:PORT where tilam-robot listens (its --listen, e.g. 127.0.0.1:8765). The "
                 "views show its stream; it reconnects by itself; Robot > Scan now / Merge now call its services");
  cli.add_option("--token", o.token,
                 "The robot's access token (--connect). Other users can read a command line: prefer the "
                 "TILAM_ROBOT_TOKEN environment variable, or the Connect dialog");
  cli.add_option("--live-timeout-s", o.live_timeout_s,
                 "--connect with --window-screenshot: the longest wait for the robot's run to end")
      ->capture_default_str();
  cli.add_option("--size", o.size, "Size of the rendered view, WIDTHxHEIGHT pixels")->capture_default_str();
  cli.add_option("--bench", o.bench,
                 "Measure instead of showing: 'render' (first frame and frame times of a large map, full and LOD) "
                 "or 'gui-latency' (the longest GUI-thread stall while a large map opens, while a live robot run is "
                 "watched, and -- with PATH -- while a session opens, merges and exports)");
  cli.add_option("--bench-points", o.bench_points, "Points of the synthetic map of --bench render and gui-latency")
      ->capture_default_str();
  cli.add_option("--bench-robot-speed", o.robot_speed,
                 "--bench gui-latency: speed of the tilam-robot --sim run it watches (K times real time)")
      ->capture_default_str();
  cli.add_option("--json", o.bench_json, "--bench: write the measurements as JSON to this file");
  cli.add_option("--bench-out", o.bench_out,
                 "--bench render: write its LOD and every-point frames as PNG into this existing directory");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }
  std::smatch m;
  const std::regex size_pattern("([1-9][0-9]{1,4})x([1-9][0-9]{1,4})");
  if (!std::regex_match(o.size, m, size_pattern))
    return (std::cerr << "--size: expected WIDTHxHEIGHT, got '" << o.size << "'\n", 2);
  const int width = std::stoi(m[1]), height = std::stoi(m[2]);
  ViewRequest request;
  const std::optional<ViewKind> view = viewKindFromString(o.view);
  if (!view)
    return (std::cerr << "--view: unknown view '" << o.view
                      << "' (expected scan, ground, terrain, trajectory, merge or map)\n",
            2);
  request.view = *view;
  request.scan = o.scan;
  if (Status s = fromString(o.method, request.method); !s) return (std::cerr << "--method: " << s.message() << "\n", 2);
  PipelineSettings settings;
  if (Status s = fromString(o.terrain, settings.terrain); !s)
    return (std::cerr << "--terrain: " << s.message() << "\n", 2);
  if (const std::optional<TerrainColoring> coloring = terrainColoringFromString(o.terrain_color))
    request.terrain_coloring = *coloring;
  else
    return (std::cerr << "--terrain-color: unknown colouring '" << o.terrain_color << "' (expected slope or sigma)\n",
            2);
  if (!o.color.empty()) {
    request.color = colorModeFromString(o.color);
    if (!request.color || *request.color == ColorMode::Fixed)
      return (
          std::cerr << "--color: unknown colour mode '" << o.color << "' (expected class, height, intensity, scan)\n",
          2);
  }
  if (!o.camera.empty() && !cameraPresetFromString(o.camera))
    return (std::cerr << "--camera: unknown preset '" << o.camera << "' (expected 3/4, top, side or follow)\n", 2);
  if (!o.screenshot.empty() && o.path.empty()) return (std::cerr << "--screenshot needs a PATH\n", 2);
  if (!o.window_screenshot.empty() && o.path.empty() == o.connect.empty())
    return (std::cerr << "--window-screenshot needs a PATH or --connect (one of them)\n", 2);
  live::LiveClientSettings robot;
  if (!o.connect.empty()) {
    Result<live::Endpoint> endpoint = live::parseEndpoint(o.connect);
    if (!endpoint) return (std::cerr << "--connect " << endpoint.message() << "\n", 2);
    if (endpoint->port == 0) return (std::cerr << "--connect '" << o.connect << "': port 0 is not a robot's port\n", 2);
    robot.host = endpoint->host;
    robot.port = endpoint->port;
    const char* token = std::getenv("TILAM_ROBOT_TOKEN");
    robot.token = !o.token.empty() ? o.token : token ? token : "";
  }
  if (!(o.live_timeout_s > 0.0)) return (std::cerr << "--live-timeout-s must be positive\n", 2);
  if (!o.bench.empty() && o.bench != "render" && o.bench != "gui-latency")
    return (std::cerr << "--bench: expected render or gui-latency, got '" << o.bench << "'\n", 2);
  if (std::getenv("DISPLAY") == nullptr && std::getenv("WAYLAND_DISPLAY") == nullptr)
    return fail("no display: set DISPLAY, or run under xvfb-run -a -s \"-screen 0 1920x1200x24\"");

  // Before QApplication: the VTK widget needs its OpenGL format as the default.
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  tilam::app::TimedApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("tilam-inspector"));
  QApplication::setOrganizationName(QStringLiteral("TILAM"));
  QApplication::setApplicationVersion(QStringLiteral(TILAM_VERSION));

  if (o.bench == "render") return tilam::app::runRenderBench(o.bench_points, width, height, o.bench_json, o.bench_out);
  if (o.bench == "gui-latency")
    return tilam::app::runGuiLatencyBench(o.path, o.bench_points, o.robot_speed, o.bench_json);
  if (!o.screenshot.empty()) return renderView(o, request, settings, width, height);

  MainWindow window;
  window.resize(width, height);
  window.show();
  if (!o.window_screenshot.empty())
    return o.connect.empty() ? grabWindow(window, o.path, o.window_screenshot)
                             : grabLiveWindow(window, robot, o.live_timeout_s, o.window_screenshot);
  if (!o.path.empty()) window.openPath(QString::fromStdString(o.path));
  if (!o.connect.empty()) window.connectToRobot(robot);
  return QApplication::exec();
}

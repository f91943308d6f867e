#include "inspector/render_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <vector>

#include <unistd.h>
#include <QApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QTimer>
#include <nlohmann/json.hpp>

#include "tilam/inspector/document.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/widgets/main_window.h"
#include "tilam/widgets/scene_view.h"
#include "tilam/widgets/task_runner.h"

namespace tilam::app {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A 200 m x 200 m hilly field with trees (trunks with crowns): ground ~85 % of the points, labelled.
PointCloud syntheticMap(std::size_t n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto height = [](double x, double y) { return 2.0 * std::sin(0.03 * x) * std::cos(0.025 * y) + 0.05 * x; };
  PointCloud cloud;
  cloud.reserve(n);
  cloud.intensity.reserve(n);
  const std::size_t ground = n * 85 / 100;
  for (std::size_t i = 0; i < ground; ++i) {
    const double x = 200.0 * u(rng) - 100.0, y = 200.0 * u(rng) - 100.0;
    cloud.points.emplace_back(x, y, height(x, y) + 0.02 * (u(rng) - 0.5));
    cloud.intensity.push_back(static_cast<float>(60.0 + 40.0 * u(rng)));
    cloud.label.push_back(PointLabel::Ground);
  }
  std::vector<Eigen::Vector2d> trees;
  for (int t = 0; t < 400; ++t) trees.emplace_back(190.0 * u(rng) - 95.0, 190.0 * u(rng) - 95.0);
  for (std::size_t i = ground; i < n; ++i) {
    const Eigen::Vector2d& c = trees[i % trees.size()];
    const double z = 4.0 * u(rng), a = 6.283185307179586 * u(rng);
    const double r = z < 2.5 ? 0.15 : 1.2 * std::sqrt(u(rng));
    cloud.points.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a), height(c.x(), c.y()) + z);
    cloud.intensity.push_back(static_cast<float>(120.0 + 60.0 * u(rng)));
    cloud.label.push_back(PointLabel::NonGround);
  }
  return cloud;
}

int printJson(const nlohmann::ordered_json& j, const std::string& path) {
  std::cout << j.dump(2) << '\n';
  if (path.empty()) return 0;
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) return (std::cerr << "tilam-inspector: " << path << ": cannot write the JSON\n", 1);
  return 0;
}

}  // namespace

int runRenderBench(std::size_t points, int width, int height, const std::string& json) {
  const fs::path dir = fs::temp_directory_path() / ("tilam-render-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path pcd = dir / "map.pcd";
  std::cerr << "writing a " << points << "-point map to " << pcd << "\n";
  CloudWriteOptions options;
  options.label_field = LabelField::Ground;  // as the inspector and `tilam export` write maps
  if (Status s = writePointCloud(pcd, syntheticMap(points), options); !s) {
    std::cerr << "tilam-inspector: " << s.message() << '\n';
    return 1;
  }
  nlohmann::ordered_json j;
  j["bench"] = "render";
  j["points"] = points;
  j["size"] = std::to_string(width) + "x" + std::to_string(height);
  j["file_bytes"] = fs::file_size(pcd);

  // The window is up before the file is opened, as in the inspector.
  widgets::SceneView view;
  view.setFixedSize(width, height);
  view.show();
  QApplication::processEvents();
  // Three times (medians): open the file, build the scene, draw the first frame; then the full resolution.
  std::vector<double> open_s, build_s, render_s, first_s, full_s;
  bool decimated = false;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const Clock::time_point t0 = Clock::now();
    Result<inspector::InspectorDocument> doc = inspector::openDocument(pcd);
    if (!doc) {
      std::cerr << "tilam-inspector: " << doc.message() << '\n';
      return 1;
    }
    open_s.push_back(since(t0));  // read (the classes come from the file's `ground` field)
    view.setCloud(std::move(doc->cloud), inspector::ColorMode::Class);  // VTK arrays, the first (decimated) frame
    first_s.push_back(since(t0));
    build_s.push_back(view.lastTimings().build_s);
    render_s.push_back(view.lastTimings().first_frame_s);
    decimated = view.showsDecimatedCopy();
    // The full resolution follows from the event loop.
    const Clock::time_point t1 = Clock::now();
    while (view.showsDecimatedCopy() && since(t1) < 120.0) QApplication::processEvents();
    view.renderNow();
    full_s.push_back(since(t0));
  }
  j["repeats"] = 3;
  j["open_median_s"] = median(open_s);
  j["scene_build_median_s"] = median(build_s);
  j["first_frame_render_median_s"] = median(render_s);
  j["first_frame_decimated"] = decimated;
  j["first_frame_total_median_s"] = median(first_s);  // from opening the file to the first frame on screen
  j["full_frame_total_median_s"] = median(full_s);    // ... to the full-resolution frame

  std::vector<double> full, lod;
  for (int lod_on = 0; lod_on < 2; ++lod_on) {
    view.setInteractiveLod(lod_on == 1);
    view.renderNow();
    for (int k = 0; k < 7; ++k) {
      view.setCameraPreset(k % 2 ? inspector::CameraPreset::Top : inspector::CameraPreset::ThreeQuarter);
      view.setInteractiveLod(lod_on == 1);
      (lod_on ? lod : full).push_back(view.renderNow());
    }
  }
  j["frame_full_median_s"] = median(full);
  j["frame_lod_median_s"] = median(lod);
  j["lod_points"] = std::min<std::size_t>(points, 400'000);
  std::error_code ec;
  fs::remove_all(dir, ec);
  return printJson(j, json);
}

int runGuiLatencyBench(const std::string& session, const std::string& json) {
  if (session.empty()) return (std::cerr << "--bench gui-latency needs a session PATH\n", 2);
  widgets::MainWindow window;
  window.resize(1280, 800);
  window.show();
  QElapsedTimer clock;
  clock.start();
  qint64 last = 0, worst = 0;
  QTimer heartbeat;
  heartbeat.setInterval(5);
  QObject::connect(&heartbeat, &QTimer::timeout, [&] {
    const qint64 now = clock.elapsed();
    worst = std::max(worst, now - last);
    last = now;
  });
  const auto phase = [&](const char* name, auto action, nlohmann::ordered_json& out) {
    QEventLoop loop;
    auto connection = QObject::connect(&window, &widgets::MainWindow::taskFinished, &loop, &QEventLoop::quit);
    QObject::connect(&window, &widgets::MainWindow::errorShown, &loop, &QEventLoop::quit);
    last = clock.elapsed();
    worst = 0;
    const qint64 start = last;
    heartbeat.start();
    action();
    if (window.tasks()->busy()) loop.exec();
    heartbeat.stop();
    QObject::disconnect(connection);
    out[name] = {{"wall_s", (clock.elapsed() - start) / 1000.0}, {"max_gui_stall_ms", worst}};
  };
  nlohmann::ordered_json j;
  j["bench"] = "gui-latency";
  j["session"] = session;
  nlohmann::ordered_json phases;
  phase(
      "open_and_run_methods", [&] { window.openPath(QString::fromStdString(session)); }, phases);
  phase(
      "icp_merge", [&] { window.mergeNextScan(); }, phases);
  phase(
      "accept", [&] { window.acceptMerge(true); }, phases);
  const fs::path out = fs::temp_directory_path() / ("tilam-latency-" + std::to_string(::getpid()) + ".pcd");
  phase(
      "export_map", [&] { window.exportMap(QString::fromStdString(out.string())); }, phases);
  std::error_code ec;
  fs::remove(out, ec);
  j["phases"] = phases;
  j["last_error"] = window.lastError().toStdString();
  return printJson(j, json);
}

}  // namespace tilam::app

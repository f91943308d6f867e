#include "inspector/render_bench.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <QApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QImage>
#include <QTimer>
#include <nlohmann/json.hpp>

#include "inspector/timed_application.h"
#include "tilam/inspector/document.h"
#include "tilam/inspector/live_model.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/widgets/live_controller.h"
#include "tilam/widgets/main_window.h"
#include "tilam/widgets/profile_chart.h"
#include "tilam/widgets/scene_builder.h"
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

// Pixel agreement of two equally sized images (the LOD frame against every point drawn).
nlohmann::ordered_json compareImages(const QImage& a_in, const QImage& b_in) {
  const QImage a = a_in.convertToFormat(QImage::Format_RGB888), b = b_in.convertToFormat(QImage::Format_RGB888);
  nlohmann::ordered_json j;
  if (a.size() != b.size() || a.isNull()) return j;
  const int w = a.width(), h = a.height();
  const auto channel = [](const QImage& img, int x, int y, int c) { return int(img.constScanLine(y)[3 * x + c]); };
  const auto blurred = [&](const QImage& img) {
    std::vector<float> out(static_cast<std::size_t>(w) * h * 3, 0.0f);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) {
          float sum = 0.0f;
          int n = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = x + dx, yy = y + dy;
              if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
              sum += static_cast<float>(channel(img, xx, yy, c));
              ++n;
            }
          out[(static_cast<std::size_t>(y) * w + x) * 3 + c] = sum / static_cast<float>(n);
        }
    return out;
  };
  std::size_t differ = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool d = false;
      for (int c = 0; c < 3; ++c) d = d || std::abs(channel(a, x, y, c) - channel(b, x, y, c)) > 24;
      differ += d;
    }
  const std::vector<float> ba = blurred(a), bb = blurred(b);
  std::size_t differ_blur = 0;
  for (std::size_t i = 0; i < ba.size(); i += 3) {
    bool d = false;
    for (int c = 0; c < 3; ++c) d = d || std::abs(ba[i + c] - bb[i + c]) > 24.0f;
    differ_blur += d;
  }
  const double total = static_cast<double>(w) * h;
  j["pixels_differing_gt24"] = differ / total;
  j["pixels_differing_gt24_after_3x3_blur"] = differ_blur / total;
  return j;
}

// Fraction of pixels that differ (> 24/255 in a channel) from the empty view's: the cloud's coverage.
double coverage(const QImage& image_in, const QImage& empty_in) {
  const QImage a = image_in.convertToFormat(QImage::Format_RGB888), e = empty_in.convertToFormat(QImage::Format_RGB888);
  if (a.size() != e.size() || a.isNull()) return 0.0;
  std::size_t covered = 0;
  for (int y = 0; y < a.height(); ++y) {
    const uchar* pa = a.constScanLine(y);
    const uchar* pe = e.constScanLine(y);
    for (int x = 0; x < 3 * a.width(); x += 3) {
      bool d = false;
      for (int c = 0; c < 3; ++c) d = d || std::abs(int(pa[x + c]) - int(pe[x + c])) > 24;
      covered += d;
    }
  }
  return covered / (static_cast<double>(a.width()) * a.height());
}

// Runs the event loop until `done`, returning the longest single event-processing slice (seconds).
template <class Done>
double longestSliceUntil(Done done, double limit_s) {
  double worst = 0.0;
  const Clock::time_point t0 = Clock::now();
  while (!done() && since(t0) < limit_s) {
    const Clock::time_point t = Clock::now();
    QApplication::processEvents(QEventLoop::AllEvents, 5);
    worst = std::max(worst, since(t));
    if (since(t) < 0.001) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return worst;
}

}  // namespace

int runRenderBench(std::size_t points, int width, int height, const std::string& json, const std::string& out_dir) {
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
  const widgets::SceneView::LodSettings lod = view.lodSettings();
  // Three times (medians): open the file; hand the cloud to the view (it builds off the GUI thread); the event
  // loop until the first frame, then until the rest budget is drawn, recording the longest GUI-thread slice.
  std::vector<double> open_s, set_s, build_s, render_s, first_s, full_s, slice_s;
  bool decimated = false;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const Clock::time_point t0 = Clock::now();
    Result<inspector::InspectorDocument> doc = inspector::openDocument(pcd);
    if (!doc) {
      std::cerr << "tilam-inspector: " << doc.message() << '\n';
      return 1;
    }
    open_s.push_back(since(t0));  // read (the classes come from the file's `ground` field)
    const Clock::time_point t1 = Clock::now();
    view.setCloud(std::move(doc->cloud), inspector::ColorMode::Class);
    const double set = since(t1);
    set_s.push_back(set);
    double slice = longestSliceUntil([&] { return !view.building(); }, 300.0);
    first_s.push_back(since(t0));
    build_s.push_back(view.lastTimings().build_s);
    render_s.push_back(view.lastTimings().first_frame_s);
    decimated = view.showsDecimatedCopy();
    slice = std::max(slice, longestSliceUntil([&] { return !view.showsDecimatedCopy() && !view.refining(); }, 120.0));
    full_s.push_back(since(t0));
    slice_s.push_back(std::max(set, slice));
  }
  j["repeats"] = 3;
  j["open_median_s"] = median(open_s);
  j["set_cloud_returns_median_s"] = median(set_s);
  j["scene_build_off_thread_median_s"] = median(build_s);  // colours, octree, VTK arrays (worker thread)
  j["first_frame_render_median_s"] = median(render_s);
  j["first_frame_moving_budget"] = decimated;
  j["first_frame_total_median_s"] = median(first_s);  // from opening the file to the first frame on screen
  j["rest_frame_total_median_s"] = median(full_s);    // ... to the frame of the rest budget
  j["longest_gui_slice_open_to_refined_median_s"] = median(slice_s);

  const fs::path shots = !out_dir.empty() && fs::is_directory(out_dir) ? fs::path(out_dir) : dir;
  // The progressive refinement (the default: the rest budget over event-loop turns) against one frame: the
  // refined frame (as left on screen) against a one-shot frame of the same nodes, and the longest GUI-thread
  // slice of each.
  {
    // Opens the map into the view with `settings`; the longest GUI-thread slice until the rest frame is drawn.
    const auto show = [&](const widgets::SceneView::LodSettings& settings) -> std::optional<double> {
      view.setLodSettings(settings);
      Result<inspector::InspectorDocument> doc = inspector::openDocument(pcd);
      if (!doc) return (std::cerr << "tilam-inspector: " << doc.message() << '\n', std::nullopt);
      const Clock::time_point t0 = Clock::now();
      view.setCloud(std::move(doc->cloud), inspector::ColorMode::Class);
      double slice = since(t0);
      slice = std::max(slice, longestSliceUntil([&] { return !view.building(); }, 300.0));
      return std::max(slice, longestSliceUntil([&] { return !view.showsDecimatedCopy() && !view.refining(); }, 120.0));
    };
    widgets::SceneView::LodSettings one_shot = lod;
    one_shot.refine_points_per_frame = 0;
    const std::optional<double> one_shot_slice = show(one_shot);
    if (!one_shot_slice) return 1;
    j["one_shot_longest_gui_slice_s"] = *one_shot_slice;
    widgets::SceneView::LodSettings progressive = lod;
    if (progressive.refine_points_per_frame == 0) progressive.refine_points_per_frame = 25'000;
    const Clock::time_point t0 = Clock::now();
    const std::optional<double> slice = show(progressive);
    if (!slice) return 1;
    j["progressive_longest_gui_slice_s"] = *slice;
    j["progressive_open_to_refined_s"] = since(t0);  // the file read included
    const fs::path progressive_png = shots / "render-bench-progressive.png";
    const fs::path one_shot_png = shots / "render-bench-one-shot.png";
    if (Status s = view.saveScreenshot(progressive_png, false); !s) return (std::cerr << s.message() << '\n', 1);
    if (Status s = view.saveScreenshot(one_shot_png); !s) return (std::cerr << s.message() << '\n', 1);
    nlohmann::ordered_json c = compareImages(QImage(QString::fromStdString(progressive_png.string())),
                                             QImage(QString::fromStdString(one_shot_png.string())));
    std::size_t exact = 0;
    const QImage a = QImage(QString::fromStdString(progressive_png.string())).convertToFormat(QImage::Format_RGB888);
    const QImage b = QImage(QString::fromStdString(one_shot_png.string())).convertToFormat(QImage::Format_RGB888);
    for (int y = 0; y < std::min(a.height(), b.height()); ++y)
      exact += std::memcmp(a.constScanLine(y), b.constScanLine(y), static_cast<std::size_t>(3 * a.width())) != 0;
    c["rows_not_identical"] = exact;
    j["progressive_vs_one_shot"] = c;
    view.setLodSettings(lod);
  }

  // Frame times at rest and while moving (the interactive budget), orbiting between two presets.
  std::vector<double> rest, moving, all;
  std::size_t rest_points = 0, moving_points = 0, all_points = 0;
  const auto frames = [&](std::vector<double>& out, std::size_t& drawn, bool interactive) {
    view.setInteractiveLod(interactive);
    view.renderNow();
    for (int k = 0; k < 7; ++k) {
      view.setCameraPreset(k % 2 ? inspector::CameraPreset::Top : inspector::CameraPreset::ThreeQuarter);
      view.setInteractiveLod(interactive);
      out.push_back(view.renderNow());
      drawn = std::max(drawn, view.drawnPoints());
    }
  };
  frames(rest, rest_points, false);
  frames(moving, moving_points, true);
  view.setInteractiveLod(false);

  // The LOD frames against every point drawn (an unlimited budget, no spacing limit), per preset.
  nlohmann::ordered_json images;
  widgets::SceneView::LodSettings everything = lod;
  everything.rest_budget_points = std::numeric_limits<std::size_t>::max();
  everything.min_spacing_px = 0.0;
  for (const inspector::CameraPreset preset : {inspector::CameraPreset::ThreeQuarter, inspector::CameraPreset::Top}) {
    const std::string name = preset == inspector::CameraPreset::Top ? "top" : "three-quarter";
    view.setLodSettings(lod);
    view.setCameraPreset(preset);
    const fs::path lod_png = shots / ("render-bench-" + name + "-lod.png");
    const fs::path full_png = shots / ("render-bench-" + name + "-all-points.png");
    if (Status s = view.saveScreenshot(lod_png); !s) return (std::cerr << s.message() << '\n', 1);
    const std::size_t lod_drawn = view.drawnPoints();
    view.setLodSettings(everything);
    view.setInteractiveLod(false);
    for (int k = 0; k < 3; ++k) all.push_back(view.renderNow());
    all_points = std::max(all_points, view.drawnPoints());
    if (Status s = view.saveScreenshot(full_png); !s) return (std::cerr << s.message() << '\n', 1);
    nlohmann::ordered_json c = compareImages(QImage(QString::fromStdString(lod_png.string())),
                                             QImage(QString::fromStdString(full_png.string())));
    c["lod_points"] = lod_drawn;
    c["lod_png"] = lod_png.string();
    c["all_points_png"] = full_png.string();
    images[name] = c;
  }
  view.setLodSettings(lod);
  // Coverage: pixels that differ from the empty view (an empty scene shows only the background).
  {
    view.setScene(inspector::Scene{});
    const fs::path empty_png = dir / "empty.png";
    if (Status s = view.saveScreenshot(empty_png); !s) return (std::cerr << s.message() << '\n', 1);
    const QImage empty(QString::fromStdString(empty_png.string()));
    for (auto& [name, c] : images.items()) {
      c["coverage_lod"] = coverage(QImage(QString::fromStdString(c["lod_png"].get<std::string>())), empty);
      c["coverage_all_points"] =
          coverage(QImage(QString::fromStdString(c["all_points_png"].get<std::string>())), empty);
    }
  }
  j["frame_rest_median_s"] = median(rest);
  j["rest_points"] = rest_points;
  j["frame_moving_median_s"] = median(moving);
  j["moving_points"] = moving_points;
  j["frame_all_points_median_s"] = median(all);
  j["all_points"] = all_points;
  j["images"] = images;

  // The command-line screenshot of the map, as a user runs it (a fresh process: read, scene, octree, frame).
  {
    const fs::path png = shots / "render-bench-screenshot.png";
    std::error_code ec;
    const std::string command = "'" + fs::read_symlink("/proc/self/exe", ec).string() + "' '" + pcd.string() +
                                "' --view map --screenshot '" + png.string() + "' --size " + std::to_string(width) +
                                "x" + std::to_string(height) + " > /dev/null";
    const Clock::time_point t0 = Clock::now();
    const int rc = std::system(command.c_str());
    j["screenshot_command_s"] = since(t0);
    j["screenshot_command_ok"] = rc == 0;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return printJson(j, json);
}

namespace {

// The GUI thread's heartbeat: a 5 ms timer; a gap between two ticks is the time the thread was busy.
class Heartbeat {
 public:
  Heartbeat() {
    timer_.setInterval(5);
    QObject::connect(&timer_, &QTimer::timeout, [this] {
      const qint64 now = clock_.nsecsElapsed();
      const double gap_ms = (now - last_ns_) / 1e6;
      if (gap_ms > worst_ms_) {
        worst_ms_ = gap_ms;
        worst_end_ns_ = now;
      }
      if (gap_ms > kStallMs) stalls_.emplace_back((last_ns_ - start_ns_) / 1e9, (now - start_ns_) / 1e9);
      over_ += gap_ms > kStallMs;
      ++ticks_;
      last_ns_ = now;
    });
    clock_.start();
  }
  void start() {
    worst_ms_ = 0.0;
    worst_end_ns_ = 0;
    stalls_.clear();
    over_ = ticks_ = 0;
    last_ns_ = start_ns_ = clock_.nsecsElapsed();
    if (auto* app = dynamic_cast<TimedApplication*>(QCoreApplication::instance())) app->startRecording(6);
    timer_.start();
  }
  nlohmann::ordered_json stop() {
    timer_.stop();
    const qint64 now = clock_.nsecsElapsed();
    if ((now - last_ns_) / 1e6 > worst_ms_) {  // the stretch after the last tick counts too
      worst_ms_ = (now - last_ns_) / 1e6;
      worst_end_ns_ = now;
    }
    nlohmann::ordered_json j = {{"wall_s", (now - start_ns_) / 1e9},
                                {"max_gui_stall_ms", worst_ms_},
                                {"max_gui_stall_ended_at_s", (worst_end_ns_ - start_ns_) / 1e9},
                                {"stalls_over_50_ms", over_},
                                {"ticks", ticks_}};
    // What held the thread: the longest event deliveries (a stall may also be work outside any event).
    if (auto* app = dynamic_cast<TimedApplication*>(QCoreApplication::instance())) {
      // The longest stalls, each with the deliveries of 2 ms or more that ended within it.
      std::sort(stalls_.begin(), stalls_.end(),
                [](const auto& a, const auto& b) { return a.second - a.first > b.second - b.first; });
      nlohmann::ordered_json stalls = nlohmann::ordered_json::array();
      for (std::size_t k = 0; k < std::min<std::size_t>(5, stalls_.size()); ++k) {
        nlohmann::ordered_json inside = nlohmann::ordered_json::array();
        for (const TimedApplication::Slice& slice : app->deliveriesBetween(stalls_[k].first, stalls_[k].second))
          inside.push_back(std::to_string(static_cast<int>(std::lround(slice.ms))) + " ms " + slice.receiver + " " +
                           slice.event);
        stalls.push_back({{"from_s", stalls_[k].first},
                          {"ms", 1000.0 * (stalls_[k].second - stalls_[k].first)},
                          {"deliveries", inside}});
      }
      j["longest_stalls"] = stalls;
      nlohmann::ordered_json events = nlohmann::ordered_json::array();
      for (const TimedApplication::Slice& slice : app->stopRecording())
        events.push_back({{"ms", slice.ms}, {"receiver", slice.receiver}, {"event", slice.event}});
      j["longest_events"] = events;
    }
    return j;
  }
  static constexpr double kStallMs = 50.0;

 private:
  QTimer timer_;
  QElapsedTimer clock_;
  qint64 last_ns_ = 0, start_ns_ = 0, worst_end_ns_ = 0;
  std::vector<std::pair<double, double>> stalls_;  // over kStallMs: from, to (s since start)
  double worst_ms_ = 0.0;
  std::uint64_t over_ = 0, ticks_ = 0;
};

// Runs the event loop until `done` or `timeout_s`; false on the timeout. It sleeps between events (a 20 ms tick
// wakes it to check): a busy wait would take a core from the robot and the renderer it measures.
bool spinUntil(const std::function<bool()>& done, double timeout_s) {
  QTimer tick;
  tick.start(20);
  const Clock::time_point t0 = Clock::now();
  while (!done()) {
    if (since(t0) > timeout_s) return false;
    QApplication::processEvents(QEventLoop::WaitForMoreEvents);
  }
  return true;
}

// The simulated robot of the live phase, started with posix_spawn: QProcess forks, and a fork marks every page of
// the inspector (a 10 M-point map is ~1 GB) copy-on-write, so that the GUI thread's first frames after it fault
// page by page (~50 ms of the first live view's frame, measured with perf). A robot is not started by the
// inspector in use; the bench's own start must not be counted against it.
class RobotProcess {
 public:
  RobotProcess() = default;
  RobotProcess(const RobotProcess&) = delete;
  RobotProcess& operator=(const RobotProcess&) = delete;
  ~RobotProcess() { stop(5.0); }

  // Empty on success, else why not.
  std::string start(const std::vector<std::string>& args) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return std::string("pipe: ") + std::strerror(errno);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int err = ::posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    if (err != 0) {
      ::close(fds[0]);
      pid_ = -1;
      return args[0] + ": " + std::strerror(err);
    }
    stderr_ = fds[0];
    ::fcntl(stderr_, F_SETFL, ::fcntl(stderr_, F_GETFL) | O_NONBLOCK);
    return {};
  }
  // What the robot wrote to stderr since the last call (never blocks).
  std::string readStderr() {
    std::string out;
    char buffer[4096];
    ssize_t n;
    while (stderr_ >= 0 && (n = ::read(stderr_, buffer, sizeof buffer)) > 0)
      out.append(buffer, static_cast<std::size_t>(n));
    return out;
  }
  bool running() { return pid_ > 0 && ::waitpid(pid_, &status_, WNOHANG) == 0; }
  // SIGTERM, then SIGKILL after `grace_s`; reaps the child.
  void stop(double grace_s) {
    if (pid_ > 0) {
      if (running()) {
        ::kill(pid_, SIGTERM);
        const auto t0 = Clock::now();
        while (running() && since(t0) < grace_s) std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (running()) {
          ::kill(pid_, SIGKILL);
          ::waitpid(pid_, &status_, 0);
        }
      }
      pid_ = -1;
    }
    if (stderr_ >= 0) ::close(stderr_);
    stderr_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int stderr_ = -1;
  int status_ = 0;
};

// Until the window's view shows the newest request at full resolution.
bool viewSettled(widgets::MainWindow& window) {
  const widgets::SceneView& view = *window.sceneView();
  return !window.tasks()->busy() && !window.sceneBuilder()->busy() && !view.building() && !view.showsDecimatedCopy() &&
         !view.refining() && !window.profileChart()->updating();
}

}  // namespace

int runGuiLatencyBench(const std::string& session, std::size_t points, double robot_speed, const std::string& json) {
  widgets::MainWindow window;
  window.resize(1280, 800);
  window.setOpenRecordingWhenRunEnds(false);
  Heartbeat heartbeat;
  nlohmann::ordered_json j;
  j["bench"] = "gui-latency";
  j["stall_target_ms"] = Heartbeat::kStallMs;
  nlohmann::ordered_json phases;
  std::string failure;
  const auto fail = [&](const std::string& why) {
    if (failure.empty()) failure = why;
  };

  // 0. The window appears and its 3D view compiles its shaders (not part of the target: nothing is open yet).
  heartbeat.start();
  window.show();
  if (!spinUntil([&] { return window.sceneView()->warmedUp(); }, 30.0))
    fail("the 3D view did not compile its shaders within 30 s");
  phases["startup"] = heartbeat.stop();

  // 1. A large map opens and is drawn.
  const fs::path dir = fs::temp_directory_path() / ("tilam-latency-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    const fs::path pcd = dir / "map.pcd";
    CloudWriteOptions options;
    options.label_field = LabelField::Ground;
    std::cerr << "writing a " << points << "-point map to " << pcd << "\n";
    if (Status s = writePointCloud(pcd, syntheticMap(points), options); !s) {
      std::cerr << "tilam-inspector: " << s.message() << '\n';
      return 1;
    }
    heartbeat.start();
    window.openPath(QString::fromStdString(pcd.string()));
    if (!spinUntil([&] { return window.document() && viewSettled(window); }, 600.0))
      fail("the " + std::to_string(points) + "-point map did not open within 600 s");
    nlohmann::ordered_json phase = heartbeat.stop();
    phase["points"] = points;
    phases["open_large_map"] = phase;
  }

  // 2. A live robot run, watched to its end.
  {
    const std::string robot_exe = QCoreApplication::applicationDirPath().toStdString() + "/tilam-robot";
    RobotProcess robot;
    std::string log;
    int port = 0;
    const std::string started =
        robot.start({robot_exe, "--sim", "--speed", std::to_string(robot_speed), "--listen", "127.0.0.1:0"});
    const bool listening = started.empty() &&
                           spinUntil(
                               [&] {
                                 log += robot.readStderr();
                                 const auto at = log.find("serving ws://127.0.0.1:");
                                 if (at != std::string::npos) port = std::atoi(log.c_str() + at + 23);
                                 return port > 0 || !robot.running();
                               },
                               120.0) &&
                           port > 0;
    if (!listening) {
      fail(robot_exe + " did not start listening: " + (started.empty() ? log : started));
    } else {
      bool ended = false;
      std::size_t updates = 0;
      auto on_end = QObject::connect(&window, &widgets::MainWindow::robotRunEnded, [&] { ended = true; });
      std::vector<double> build_ms, render_ms;
      auto on_view = QObject::connect(&window, &widgets::MainWindow::viewShown, [&] {
        ++updates;
        build_ms.push_back(1000.0 * window.sceneView()->lastTimings().build_s);
        render_ms.push_back(1000.0 * window.sceneView()->lastTimings().first_frame_s);
      });
      live::LiveClientSettings link;
      link.port = static_cast<std::uint16_t>(port);
      heartbeat.start();
      window.connectToRobot(link);
      if (!spinUntil([&] { return ended; }, 900.0)) fail("the robot's run did not end within 900 s");
      spinUntil([&] { return viewSettled(window); }, 60.0);
      nlohmann::ordered_json phase = heartbeat.stop();
      phase["robot_speed"] = robot_speed;
      phase["view_updates"] = updates;
      // Where an update's GUI-thread time goes: the view's VTK data, and its first frame.
      phase["view_update_build_median_ms"] = median(build_ms);
      phase["view_update_render_median_ms"] = median(render_ms);
      phase["view_update_build_max_ms"] = build_ms.empty() ? 0.0 : *std::max_element(build_ms.begin(), build_ms.end());
      const inspector::LiveSnapshot live = window.live()->snapshot();
      phase["map_points"] = live.map_W ? live.map_W->size() : 0;
      phase["scans_merged"] = live.status.scans_merged;
      phases["live_session"] = phase;
      QObject::disconnect(on_end);
      QObject::disconnect(on_view);
      window.disconnectFromRobot();
    }
    robot.stop(20.0);
  }

  // 3. A session: opened (its methods run or read), merged, accepted, exported.
  if (!session.empty()) {
    const auto phase = [&](const char* name, const std::function<void()>& action) {
      heartbeat.start();
      action();
      if (!spinUntil([&] { return viewSettled(window); }, 600.0)) fail(std::string(name) + " did not finish");
      phases[name] = heartbeat.stop();
    };
    phase("open_and_run_methods", [&] { window.openPath(QString::fromStdString(session)); });
    phase("icp_merge", [&] { window.mergeNextScan(); });
    phase("accept", [&] { window.acceptMerge(true); });
    const fs::path out = dir / "exported-map.pcd";
    phase("export_map", [&] { window.exportMap(QString::fromStdString(out.string())); });
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  j["phases"] = phases;
  double worst = 0.0;
  for (const auto& [name, phase] : phases.items())
    if (name != "startup") worst = std::max(worst, phase["max_gui_stall_ms"].get<double>());
  j["max_gui_stall_ms"] = worst;
  j["target_met"] = worst <= Heartbeat::kStallMs;
  j["last_error"] = !failure.empty() ? failure : window.lastError().toStdString();
  const int rc = printJson(j, json);
  return failure.empty() ? rc : 1;
}

}  // namespace tilam::app

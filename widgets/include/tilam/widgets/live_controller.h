#pragma once
// Watching a robot live (docs/architecture.md §Live monitoring): tilam-robot's stream -> inspector::LiveModel ->
// the same views as for files.

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <QObject>
#include <QString>
#include <QTimer>

#include "tilam/inspector/live_model.h"
#include "tilam/live/live_client.h"
#include "tilam/widgets/scene_builder.h"

namespace tilam::widgets {

/// Connects to a robot with a live::LiveClient (which reconnects by itself, with back-off), feeds what arrives
/// into an inspector::LiveModel (on the client's thread, under a lock), and rebuilds the shown view from
/// snapshots on a SceneBuilder, at most every min_rebuild_interval_ms and never more than one build at a time,
/// so the GUI thread only swaps finished scenes in. "Scan now" and "Merge now" call the robot's services.
/// GUI thread only.
class LiveController : public QObject {
  Q_OBJECT

 public:
  explicit LiveController(QObject* parent = nullptr);
  ~LiveController() override;

  /// Connects (replacing any connection) and forgets the previous robot's state. Errors: bad settings.
  [[nodiscard]] Status connectTo(const live::LiveClientSettings& settings);
  /// Closes the connection; the last scenes stay shown.
  void disconnectFromRobot();
  bool connected() const { return client_ != nullptr; }
  /// "ws://host:port" of the robot (empty when not connected).
  QString url() const;

  /// The view the live scenes show, and their cloud colours (default per view).
  void setView(inspector::ViewKind view, std::optional<inspector::ColorMode> mode);
  inspector::ViewKind view() const { return view_; }

  /// Calls the robot's service `name` ("/tilam/scan_now", "/tilam/merge_now") with "{}"; serviceReplied follows.
  void callService(const QString& name);

  /// A copy of the robot's picture (cheap: the clouds are shared).
  inspector::LiveSnapshot snapshot() const;
  /// The link's counters (rates, latency); empty when not connected.
  std::optional<live::LiveClientStats> linkStats() const;
  /// One line for the status bar: link state, robot state, rates, latency.
  QString statusLine() const;
  /// Messages that did not decode (each is logged once a second at most).
  std::uint64_t badMessages() const;

  SceneBuilder& builder() { return builder_; }
  /// The revision of the picture the last scenesReady showed (LiveSnapshot::revision); 0 before.
  std::uint64_t shownRevision() const { return shown_revision_; }
  int min_rebuild_interval_ms = 200;

 signals:
  /// New scenes of the current view; `first`: the camera takes the scene's preset (until the view of this
  /// connection has points or a surface to frame); otherwise it stays where the operator put it.
  void scenesReady(std::vector<inspector::Scene> scenes, bool first);
  void linkChanged(live::LinkState state, const QString& message);
  /// The robot's run ended (its status says finished, stopped or failed); `record_dir` as the robot reports it.
  void runEnded(const QString& state, const QString& record_dir);
  void serviceReplied(const QString& name, bool ok, const QString& message);
  void logged(const QString& line);

 private:
  void onChanged();
  void rebuild();

  mutable std::mutex mutex_;    // guards model_ and the counters below
  inspector::LiveModel model_;  // written on the client thread
  std::uint64_t bad_messages_ = 0;
  std::string last_bad_message_;
  bool notify_posted_ = false;

  std::unique_ptr<live::LiveClient> client_;
  QString url_;
  inspector::ViewKind view_ = inspector::ViewKind::Map;
  std::optional<inspector::ColorMode> mode_;
  bool first_ = true;
  bool build_running_ = false;
  bool rebuild_wanted_ = false;
  std::uint64_t built_revision_ = 0;
  std::uint64_t shown_revision_ = 0;
  bool run_ended_ = false;
  QTimer throttle_;
  QTimer log_timer_;
  std::uint64_t logged_bad_ = 0;
  SceneBuilder builder_;
};

}  // namespace tilam::widgets

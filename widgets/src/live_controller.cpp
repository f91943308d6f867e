#include "tilam/widgets/live_controller.h"

#include <utility>

#include <nlohmann/json.hpp>

#include "tilam/foxglove/topics.h"
#include "tilam/widgets/controller.h"

namespace tilam::widgets {

using inspector::LiveSnapshot;

namespace {

// The service reply's "message" when it has one, else the payload itself.
QString replyMessage(const std::string& payload) {
  try {
    const nlohmann::json j = nlohmann::json::parse(payload);
    if (j.is_object() && j.contains("message") && j["message"].is_string()) return q(j["message"].get<std::string>());
  } catch (const nlohmann::json::exception&) {
  }
  return q(payload);
}

QString rate(double hz) { return QString::number(hz, 'f', hz < 10.0 ? 1 : 0); }

}  // namespace

LiveController::LiveController(QObject* parent) : QObject(parent) {
  throttle_.setSingleShot(true);
  connect(&throttle_, &QTimer::timeout, this, [this] {
    if (!rebuild_wanted_) return;
    rebuild_wanted_ = false;
    rebuild();
  });
  log_timer_.setInterval(1000);
  connect(&log_timer_, &QTimer::timeout, this, [this] {
    std::lock_guard<std::mutex> lock(mutex_);
    if (bad_messages_ == logged_bad_) return;
    emit logged(
        tr("%1 live messages did not decode; the last: %2").arg(bad_messages_ - logged_bad_).arg(q(last_bad_message_)));
    logged_bad_ = bad_messages_;
  });
}

LiveController::~LiveController() { disconnectFromRobot(); }

Status LiveController::connectTo(const live::LiveClientSettings& settings_in) {
  disconnectFromRobot();
  live::LiveClientSettings settings = settings_in;
  namespace t = foxglove::topics;
  settings.topics = {t::kPose, t::kTrajectory, t::kScan, t::kMap, t::kTerrain, t::kStatus};
  if (Status s = settings.validate(); !s) return s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    model_.clear();
    bad_messages_ = logged_bad_ = 0;
    notify_posted_ = false;
  }
  first_ = true;
  run_ended_ = false;
  built_revision_ = 0;

  live::LiveClient::Callbacks callbacks;
  // All on the client's thread, one at a time. The client is stopped (its thread joined) before this object
  // goes, so `this` outlives every callback; what the GUI must see is queued to it.
  callbacks.on_link_state = [this](live::LinkState state, const std::string& message) {
    if (state == live::LinkState::Connected) {
      // A (re)connection: the latched channels send the robot's whole state again, perhaps of a restarted run.
      std::lock_guard<std::mutex> lock(mutex_);
      model_.clear();
    }
    QMetaObject::invokeMethod(
        this, [this, state, message = q(message)] { emit linkChanged(state, message); }, Qt::QueuedConnection);
  };
  callbacks.on_server_info = [this](const live::ServerInfo& info) {
    std::lock_guard<std::mutex> lock(mutex_);
    model_.setRobotName(info.name);
  };
  callbacks.on_message = [this](const live::Channel& channel, std::uint64_t, std::string_view payload) {
    std::lock_guard<std::mutex> lock(mutex_);
    Result<bool> changed = model_.apply(channel.spec.topic, payload);
    if (!changed) {
      ++bad_messages_;
      last_bad_message_ = changed.message();
      return;
    }
    if (*changed && !notify_posted_) {
      notify_posted_ = true;
      QMetaObject::invokeMethod(this, &LiveController::onChanged, Qt::QueuedConnection);
    }
  };
  callbacks.on_status = [this](const live::StatusMessage& status) {
    QMetaObject::invokeMethod(
        this, [this, text = q(status.message)] { emit logged(tr("robot says: %1").arg(text)); }, Qt::QueuedConnection);
  };
  Result<std::unique_ptr<live::LiveClient>> client = live::LiveClient::start(settings, std::move(callbacks));
  if (!client) return client.error();
  client_ = std::move(client).value();
  url_ = QStringLiteral("ws://%1:%2").arg(q(settings.host)).arg(settings.port);
  log_timer_.start();
  emit logged(tr("connecting to %1").arg(url_));
  return Status::ok();
}

void LiveController::disconnectFromRobot() {
  if (!client_) return;
  client_->stop();
  client_.reset();
  log_timer_.stop();
  emit logged(tr("disconnected from %1").arg(url_));
  url_.clear();
}

QString LiveController::url() const { return url_; }

void LiveController::setView(inspector::ViewKind view, std::optional<inspector::ColorMode> mode) {
  view_ = view;
  mode_ = mode;
  first_ = true;
  built_revision_ = 0;
  if (build_running_) {
    rebuild_wanted_ = true;
    return;
  }
  rebuild();
}

void LiveController::onChanged() {
  bool ended = false;
  QString state, record_dir;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    notify_posted_ = false;
    const inspector::RobotStatus& status = model_.snapshot().status;
    ended = status.ended();
    state = q(status.state);
    record_dir = q(status.record_dir);
  }
  if (ended && !run_ended_) {
    run_ended_ = true;
    emit runEnded(state, record_dir);
  } else if (!ended) {
    run_ended_ = false;  // a restarted robot runs again
  }
  if (build_running_ || throttle_.isActive()) {
    rebuild_wanted_ = true;
    return;
  }
  rebuild();
}

void LiveController::rebuild() {
  LiveSnapshot snapshot = this->snapshot();
  if (snapshot.revision == built_revision_ && built_revision_ != 0) return;
  build_running_ = true;
  const inspector::ViewKind view = view_;
  const std::optional<inspector::ColorMode> mode = mode_;
  const std::uint64_t revision = snapshot.revision;
  builder_.request(
      [snapshot = std::move(snapshot), view, mode] { return inspector::buildLiveView(snapshot, view, mode); },
      [this, revision](SceneBuilder::Scenes scenes) {
        build_running_ = false;
        built_revision_ = revision;
        if (scenes) {
          // The camera takes the view's preset until the view has points or a surface to frame.
          const inspector::Scene& front = scenes->front();
          const bool framed = !front.clouds.empty() || !front.surfaces.empty();
          shown_revision_ = revision;
          emit scenesReady(std::move(*scenes), first_);
          if (framed) first_ = false;
        } else {
          emit logged(q(scenes.message()));
        }
        throttle_.start(min_rebuild_interval_ms);
      });
}

void LiveController::callService(const QString& name) {
  if (!client_) {
    emit serviceReplied(name, false, tr("not connected to a robot"));
    return;
  }
  client_->callService(name.toStdString(), "{}", [this, name](Result<std::string> reply) {
    const bool ok = static_cast<bool>(reply);
    const QString message = ok ? replyMessage(*reply) : q(reply.message());
    QMetaObject::invokeMethod(
        this, [this, name, ok, message] { emit serviceReplied(name, ok, message); }, Qt::QueuedConnection);
  });
  emit logged(tr("called %1").arg(name));
}

LiveSnapshot LiveController::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return model_.snapshot();
}

std::optional<live::LiveClientStats> LiveController::linkStats() const {
  if (!client_) return std::nullopt;
  return client_->stats();
}

std::uint64_t LiveController::badMessages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bad_messages_;
}

QString LiveController::statusLine() const {
  const std::optional<live::LiveClientStats> stats = linkStats();
  if (!stats) return tr("not connected to a robot");
  switch (stats->state) {
    case live::LinkState::Connecting:
      return tr("robot %1: connecting…").arg(url_);
    case live::LinkState::Disconnected:
      return tr("robot %1: link lost, reconnecting (%2 reconnects so far)").arg(url_).arg(stats->reconnects);
    case live::LinkState::Connected:
      break;
  }
  const LiveSnapshot s = snapshot();
  QString line = tr("robot %1 (%2)").arg(s.robot.empty() ? url_ : q(s.robot), url_);
  if (!s.status.state.empty())
    line += tr(": %1 at t %2 s, %3 scans used, %4 merged, map %5 points")
                .arg(q(s.status.state))
                .arg(s.status.t_s, 0, 'f', 1)
                .arg(s.status.scans_used)
                .arg(s.status.scans_merged)
                .arg(s.status.map_points);
  const auto pose = stats->topics.find(foxglove::topics::kPose);
  if (pose != stats->topics.end())
    line += tr(" · pose %1 Hz, latency %2 ms")
                .arg(rate(pose->second.rate_hz))
                .arg(1000.0 * pose->second.last_latency_s, 0, 'f', 0);
  const auto scan = stats->topics.find(foxglove::topics::kScan);
  if (scan != stats->topics.end()) line += tr(" · %1 scans received").arg(scan->second.messages);
  if (const std::uint64_t bad = badMessages()) line += tr(" · %1 bad messages").arg(bad);
  return line;
}

}  // namespace tilam::widgets

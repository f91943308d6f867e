#pragma once
// Scenes built off the GUI thread: a view of a 10 M-point map, or a live robot's update, is assembled on a worker
// while the GUI thread goes on drawing (docs/architecture.md §Threading).

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <QObject>

#include "tilam/core/result.h"
#include "tilam/inspector/scene.h"

namespace tilam::widgets {

/// One worker thread that builds scenes, one job at a time. A request made while a job runs waits; a newer
/// request replaces a waiting one (the newest state wins, nothing piles up). Each finished job's `done` runs on
/// the GUI thread, in request order. GUI-thread object; the destructor drops waiting requests and joins the
/// worker (a running job finishes first; its `done` is not called).
class SceneBuilder : public QObject {
  Q_OBJECT

 public:
  using Scenes = Result<std::vector<inspector::Scene>>;
  /// Runs on the worker: must not touch Qt widgets; everything it reads it owns or shares read-only.
  using Job = std::function<Scenes()>;
  /// Runs on the GUI thread with the job's result.
  using Done = std::function<void(Scenes)>;

  explicit SceneBuilder(QObject* parent = nullptr);
  ~SceneBuilder() override;

  void request(Job job, Done done);
  /// A job runs, waits, or its result has not been handed to `done` yet.
  bool busy() const { return outstanding_ > 0; }
  /// Requests whose job was replaced before it ran (for the status bar and the tests).
  std::uint64_t superseded() const { return superseded_; }

 signals:
  /// After a `done` ran and nothing else is outstanding.
  void idle();

 private:
  struct Request {
    Job job;
    Done done;
  };
  void run();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> waiting_;
  bool stopping_ = false;
  std::thread worker_;
  int outstanding_ = 0;  // GUI thread only
  std::uint64_t superseded_ = 0;
};

}  // namespace tilam::widgets

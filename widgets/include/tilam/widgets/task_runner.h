#pragma once
// Long work off the GUI thread: one job at a time, progress and results handed back as queued calls.

#include <atomic>
#include <functional>
#include <memory>
#include <thread>

#include <QObject>
#include <QString>

#include "tilam/core/progress.h"

namespace tilam::widgets {

/// Runs jobs on a worker thread. A job gets a ProgressCallback (thread-safe; returns false once Cancel was
/// asked) and returns the continuation to run on the GUI thread with its result, captured by value.
/// GUI-thread object; the destructor cancels and joins a running job.
class TaskRunner : public QObject {
  Q_OBJECT

 public:
  using Continuation = std::function<void()>;
  using Job = std::function<Continuation(const ProgressCallback& progress)>;

  explicit TaskRunner(QObject* parent = nullptr);
  ~TaskRunner() override;

  /// Starts `job` unless one is running (then false). `title` names it in the progress bar and the log.
  bool start(const QString& title, Job job);
  bool busy() const { return busy_; }
  /// Asks the running job to stop at its next progress report.
  void cancel();
  /// Whether the running (or last) job was asked to stop.
  bool cancelRequested() const;

 signals:
  void started(const QString& title);
  /// fraction in [0, 1], at most every 50 ms.
  void progressed(double fraction, const QString& step);
  /// After the continuation ran. `cancelled`: Cancel was asked during the job.
  void finished(const QString& title, bool cancelled);

 private:
  struct Shared;
  std::shared_ptr<Shared> shared_;
  std::thread worker_;
  bool busy_ = false;
};

}  // namespace tilam::widgets

#include "tilam/widgets/task_runner.h"

#include <chrono>
#include <mutex>
#include <string>

#include <QMetaObject>

namespace tilam::widgets {

// What the worker and the GUI share: the cancel flag and the progress throttle. Lives as long as either side.
struct TaskRunner::Shared {
  std::atomic<bool> cancel{false};
  std::mutex mutex;
  std::chrono::steady_clock::time_point last_report{};
};

TaskRunner::TaskRunner(QObject* parent) : QObject(parent) {}

TaskRunner::~TaskRunner() {
  if (shared_) shared_->cancel = true;
  if (worker_.joinable()) worker_.join();
}

bool TaskRunner::start(const QString& title, Job job) {
  if (busy_) return false;
  if (worker_.joinable()) worker_.join();  // the previous job has finished: its continuation ran
  busy_ = true;
  shared_ = std::make_shared<Shared>();
  emit started(title);
  // The destructor joins the worker, so `this` outlives it; calls queued to a deleted object are dropped.
  TaskRunner* self = this;
  std::shared_ptr<Shared> shared = shared_;
  const ProgressCallback progress = [self, shared](double fraction, std::string_view step) {
    if (shared->cancel) return false;
    {
      std::lock_guard<std::mutex> lock(shared->mutex);
      const auto now = std::chrono::steady_clock::now();
      if (now - shared->last_report < std::chrono::milliseconds(50) && fraction < 1.0) return true;
      shared->last_report = now;
    }
    const QString text = QString::fromUtf8(step.data(), static_cast<int>(step.size()));
    QMetaObject::invokeMethod(
        self, [self, fraction, text] { emit self->progressed(fraction, text); }, Qt::QueuedConnection);
    return !shared->cancel;
  };
  worker_ = std::thread([self, shared, title, job = std::move(job), progress] {
    Continuation done = job(progress);
    QMetaObject::invokeMethod(
        self,
        [self, shared, title, done = std::move(done)] {
          self->busy_ = false;
          if (done) done();
          emit self->finished(title, shared->cancel);
        },
        Qt::QueuedConnection);
  });
  return true;
}

void TaskRunner::cancel() {
  if (shared_) shared_->cancel = true;
}

bool TaskRunner::cancelRequested() const { return shared_ && shared_->cancel; }

}  // namespace tilam::widgets

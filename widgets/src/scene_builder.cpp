#include "tilam/widgets/scene_builder.h"

#include <utility>

namespace tilam::widgets {

SceneBuilder::SceneBuilder(QObject* parent) : QObject(parent), worker_([this] { run(); }) {}

SceneBuilder::~SceneBuilder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    waiting_.reset();
  }
  wake_.notify_all();
  worker_.join();
}

void SceneBuilder::request(Job job, Done done) {
  bool replaced = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    replaced = waiting_.has_value();
    waiting_ = Request{std::move(job), std::move(done)};
  }
  if (replaced)
    ++superseded_;
  else
    ++outstanding_;
  wake_.notify_one();
}

void SceneBuilder::run() {
  for (;;) {
    Request r;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || waiting_.has_value(); });
      if (stopping_) return;
      r = std::move(*waiting_);
      waiting_.reset();
    }
    Scenes scenes = r.job();
    // Queued to this object: Qt drops the call if the builder is gone by then (the destructor joined us first,
    // so `this` is alive while the call is posted).
    QMetaObject::invokeMethod(
        this,
        [this, done = std::move(r.done), scenes = std::move(scenes)]() mutable {
          done(std::move(scenes));
          if (--outstanding_ == 0) emit idle();
        },
        Qt::QueuedConnection);
  }
}

}  // namespace tilam::widgets

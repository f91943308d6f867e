#include "inspector/timed_application.h"

#include <algorithm>
#include <utility>

#include <QEvent>
#include <QMetaEnum>

namespace tilam::app {

TimedApplication::TimedApplication(int& argc, char** argv) : QApplication(argc, argv) {}

void TimedApplication::startRecording(std::size_t keep) {
  keep_ = std::max<std::size_t>(1, keep);
  longest_.clear();
  log_.clear();
  since_start_.start();
  recording_ = true;
}

std::vector<TimedApplication::Slice> TimedApplication::deliveriesBetween(double from_s, double to_s) const {
  std::vector<Slice> out;
  for (const Slice& slice : log_)
    if (slice.ended_s >= from_s && slice.ended_s <= to_s) out.push_back(slice);
  return out;
}

std::vector<TimedApplication::Slice> TimedApplication::stopRecording() {
  recording_ = false;
  std::vector<Slice> out = std::move(longest_);
  longest_.clear();
  std::sort(out.begin(), out.end(), [](const Slice& a, const Slice& b) { return a.ms > b.ms; });
  return out;
}

bool TimedApplication::notify(QObject* receiver, QEvent* event) {
  if (!recording_ || depth_ > 0) {
    ++depth_;
    const bool handled = QApplication::notify(receiver, event);
    --depth_;
    return handled;
  }
  // Named before delivery: the receiver may be deleted by its own event (DeferredDelete).
  const QEvent::Type type = event->type();
  std::string name = receiver->metaObject()->className();
  if (!receiver->objectName().isEmpty()) name += " '" + receiver->objectName().toStdString() + "'";
  ++depth_;
  clock_.start();
  const bool handled = QApplication::notify(receiver, event);
  const double ms = clock_.nsecsElapsed() / 1e6;
  --depth_;
  const auto slice = [&] {
    const char* key = QMetaEnum::fromType<QEvent::Type>().valueToKey(type);
    return Slice{ms, since_start_.nsecsElapsed() / 1e9, name, key ? key : std::to_string(static_cast<int>(type))};
  };
  if (ms >= 2.0) log_.push_back(slice());
  if (longest_.size() < keep_ || ms > longest_.back().ms) {
    longest_.push_back(slice());
    std::sort(longest_.begin(), longest_.end(), [](const Slice& a, const Slice& b) { return a.ms > b.ms; });
    if (longest_.size() > keep_) longest_.pop_back();
  }
  return handled;
}

}  // namespace tilam::app

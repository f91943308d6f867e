#pragma once
// The inspector's QApplication, which can record the longest event deliveries on the GUI thread: what
// `--bench gui-latency` names when it finds a stall.

#include <cstddef>
#include <string>
#include <vector>

#include <QApplication>
#include <QElapsedTimer>

namespace tilam::app {

class TimedApplication : public QApplication {
 public:
  TimedApplication(int& argc, char** argv);

  /// One outermost event delivery: how long it held the GUI thread, the receiver's class (and object name,
  /// when set) and the event's type.
  struct Slice {
    double ms = 0.0;
    double ended_s = 0.0;  ///< since startRecording
    std::string receiver;
    std::string event;
  };
  /// Starts recording (clears what was recorded); the `keep` longest deliveries are kept.
  void startRecording(std::size_t keep = 8);
  /// Stops recording and returns the longest deliveries since startRecording, longest first.
  std::vector<Slice> stopRecording();
  /// The deliveries of at least 2 ms since startRecording that ended within [from_s, to_s], in order.
  std::vector<Slice> deliveriesBetween(double from_s, double to_s) const;

  bool notify(QObject* receiver, QEvent* event) override;

 private:
  bool recording_ = false;
  int depth_ = 0;  // nested deliveries (processEvents inside a handler) count in their outermost one
  std::size_t keep_ = 8;
  std::vector<Slice> longest_;
  std::vector<Slice> log_;  // every delivery of 2 ms or more (a few thousand in a bench phase)
  QElapsedTimer clock_, since_start_;
};

}  // namespace tilam::app

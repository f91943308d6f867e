// TaskRunner: jobs run on a worker while the GUI thread's event loop goes on; progress and results come back
// on the GUI thread; Cancel reaches the job.
#include "tilam/widgets/task_runner.h"

#include <atomic>
#include <future>
#include <thread>

#include <gtest/gtest.h>
#include <QApplication>
#include <QSignalSpy>
#include <QTimer>

#include "widgets_test_env.h"

namespace tilam::widgets {
namespace {

constexpr int kWaitMs = 60'000;  // bound for a hang, not a speed limit

class TaskRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "the tests need an X display: run under xvfb-run";
  }
};

// The job can only finish after the GUI thread's timer fired: if start() ran the job on the GUI thread, or
// the job blocked the event loop, the timer could not fire and the job would never end.
TEST_F(TaskRunnerTest, JobRunsWhileTheGuiEventLoopGoesOn) {
  TaskRunner runner;
  std::promise<void> released;
  std::shared_future<void> gate = released.get_future().share();
  const std::thread::id gui = std::this_thread::get_id();
  std::thread::id worker, continuation;
  QSignalSpy finished(&runner, &TaskRunner::finished);
  ASSERT_TRUE(runner.start(QStringLiteral("wait for the GUI"), [&, gate](const ProgressCallback&) {
    worker = std::this_thread::get_id();
    gate.wait();
    return TaskRunner::Continuation([&] { continuation = std::this_thread::get_id(); });
  }));
  EXPECT_TRUE(runner.busy());
  QTimer::singleShot(20, [&] { released.set_value(); });
  ASSERT_TRUE(finished.wait(kWaitMs));
  EXPECT_NE(worker, gui);
  EXPECT_EQ(continuation, gui);
  EXPECT_FALSE(runner.busy());
  EXPECT_FALSE(finished.takeFirst().at(1).toBool());
}

TEST_F(TaskRunnerTest, SecondJobIsRefusedWhileOneRuns) {
  TaskRunner runner;
  std::promise<void> released;
  std::shared_future<void> gate = released.get_future().share();
  QSignalSpy finished(&runner, &TaskRunner::finished);
  ASSERT_TRUE(runner.start(QStringLiteral("first"), [gate](const ProgressCallback&) {
    gate.wait();
    return TaskRunner::Continuation();
  }));
  EXPECT_FALSE(
      runner.start(QStringLiteral("second"), [](const ProgressCallback&) { return TaskRunner::Continuation(); }));
  released.set_value();
  ASSERT_TRUE(finished.wait(kWaitMs));
  EXPECT_TRUE(
      runner.start(QStringLiteral("third"), [](const ProgressCallback&) { return TaskRunner::Continuation(); }));
  ASSERT_TRUE(finished.wait(kWaitMs));
}

TEST_F(TaskRunnerTest, CancelMakesTheProgressCallbackReturnFalse) {
  TaskRunner runner;
  std::atomic<int> reports{0};
  QSignalSpy finished(&runner, &TaskRunner::finished);
  ASSERT_TRUE(runner.start(QStringLiteral("loop until cancelled"), [&](const ProgressCallback& progress) {
    while (progress(0.5, "working")) {
      ++reports;
      std::this_thread::yield();
    }
    return TaskRunner::Continuation();
  }));
  QTimer::singleShot(10, [&] { runner.cancel(); });
  ASSERT_TRUE(finished.wait(kWaitMs));
  EXPECT_TRUE(finished.takeFirst().at(1).toBool()) << "finished says it was cancelled";
  EXPECT_TRUE(runner.cancelRequested());
}

TEST_F(TaskRunnerTest, ProgressArrivesOnTheGuiThread) {
  TaskRunner runner;
  const std::thread::id gui = std::this_thread::get_id();
  std::vector<double> fractions;
  bool on_gui = true;
  QObject::connect(&runner, &TaskRunner::progressed, [&](double f, const QString&) {
    fractions.push_back(f);
    on_gui = on_gui && std::this_thread::get_id() == gui;
  });
  QSignalSpy finished(&runner, &TaskRunner::finished);
  ASSERT_TRUE(runner.start(QStringLiteral("report"), [](const ProgressCallback& progress) {
    progress(0.0, "start");
    progress(1.0, "done");  // the last report always goes through the throttle
    return TaskRunner::Continuation();
  }));
  ASSERT_TRUE(finished.wait(kWaitMs));
  QApplication::processEvents();
  ASSERT_FALSE(fractions.empty());
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_TRUE(on_gui);
}

}  // namespace
}  // namespace tilam::widgets

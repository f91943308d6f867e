// TaskRunner: jobs run on a worker while the GUI thread's event loop goes on; progress and results come back
// on the GUI thread; Cancel reaches the job.
#include "tilam/widgets/task_runner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <thread>
#include <vector>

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

// Cancel is asked when the first report arrives on the GUI thread; from then on every report returns false
// (the job's loop ends, and a further report is refused too), and no report is queued after the cancel.
TEST_F(TaskRunnerTest, CancelMakesTheProgressCallbackReturnFalse) {
  TaskRunner runner;
  std::atomic<int> reports{0};  // reports that returned true
  std::atomic<int> refused{0};  // reports that returned false
  int received = 0;
  QObject::connect(&runner, &TaskRunner::progressed, [&](double, const QString&) {
    if (++received == 1) runner.cancel();
  });
  QSignalSpy finished(&runner, &TaskRunner::finished);
  ASSERT_TRUE(runner.start(QStringLiteral("loop until cancelled"), [&](const ProgressCallback& progress) {
    while (progress(0.5, "working")) {
      ++reports;
      std::this_thread::yield();
    }
    ++refused;
    if (!progress(0.9, "after the cancel")) ++refused;
    return TaskRunner::Continuation();
  }));
  ASSERT_TRUE(finished.wait(kWaitMs));
  QApplication::processEvents();
  EXPECT_TRUE(finished.takeFirst().at(1).toBool()) << "finished says it was cancelled";
  EXPECT_TRUE(runner.cancelRequested());
  EXPECT_EQ(refused.load(), 2) << "after the cancel every report returns false";
  EXPECT_GE(received, 1) << "the cancel came from a report";
  // Each report that reached the GUI returned true, except possibly the one during which the cancel came.
  EXPECT_LE(received, reports.load() + 1);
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
    progress(0.0, "start");  // the first report goes through (nothing reported before)
    progress(1.0, "done");   // the last report always goes through the throttle
    return TaskRunner::Continuation();
  }));
  ASSERT_TRUE(finished.wait(kWaitMs));
  QApplication::processEvents();
  EXPECT_EQ(fractions, (std::vector<double>{0.0, 1.0}));
  EXPECT_TRUE(on_gui);
}

// The throttle: of many reports in a row, at most one per 50 ms reaches the GUI (plus the final 1.0), in order.
// The bound is computed from the time the job took, so a slow machine does not fail it.
TEST_F(TaskRunnerTest, ProgressIsThrottledToOneReportPerFiftyMilliseconds) {
  TaskRunner runner;
  std::vector<double> fractions;
  QObject::connect(&runner, &TaskRunner::progressed, [&](double f, const QString&) { fractions.push_back(f); });
  QSignalSpy finished(&runner, &TaskRunner::finished);
  constexpr int kReports = 20000;
  std::atomic<long long> elapsed_ms{0};
  ASSERT_TRUE(runner.start(QStringLiteral("many reports"), [&](const ProgressCallback& progress) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < kReports; ++i) progress(0.5 * i / kReports, "step");
    elapsed_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count();
    progress(1.0, "done");
    return TaskRunner::Continuation();
  }));
  ASSERT_TRUE(finished.wait(kWaitMs));
  QApplication::processEvents();
  ASSERT_GE(fractions.size(), 2u);
  EXPECT_EQ(fractions.front(), 0.0) << "the first report goes through";
  EXPECT_EQ(fractions.back(), 1.0) << "the last report goes through";
  EXPECT_LE(static_cast<long long>(fractions.size()) - 1, 1 + elapsed_ms.load() / 50)
      << fractions.size() << " reports reached the GUI in " << elapsed_ms.load() << " ms";
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end())) << "queued in the order reported";
}

}  // namespace
}  // namespace tilam::widgets

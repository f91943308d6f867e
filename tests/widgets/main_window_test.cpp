// The main window's workflows with QTest: open, merge (accept, reject, cancel, undo), export, error dialogs.
#include "tilam/widgets/main_window.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <QApplication>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTimer>

#include "tilam/core/pipeline/report.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/tum.h"
#include "tilam/widgets/merge_panel.h"
#include "tilam/widgets/parameters_panel.h"
#include "tilam/widgets/scene_builder.h"
#include "tilam/widgets/scene_view.h"
#include "tilam/widgets/task_runner.h"
#include "widgets_test_env.h"

namespace tilam::widgets {
namespace {

using inspector::InspectorDocument;

namespace fs = std::filesystem;

constexpr int kWaitMs = 120'000;  // a generous bound for a background task on a loaded machine; not a speed test

class MainWindowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "rendering tests need an X display: run under xvfb-run";
    window_ = std::make_unique<MainWindow>();
    window_->resize(1024, 700);
    window_->show();
  }
  void TearDown() override {
    closeDialogs();
    window_.reset();
  }

  // Runs `action` and waits until the background task it started has finished (its continuation ran).
  ::testing::AssertionResult runTask(const std::function<void()>& action, bool* cancelled = nullptr) {
    QSignalSpy finished(window_.get(), &MainWindow::taskFinished);
    action();
    if (!window_->tasks()->busy() && finished.count() == 0) return ::testing::AssertionFailure() << "no task started";
    if (finished.count() == 0 && !finished.wait(kWaitMs)) return ::testing::AssertionFailure() << "task never finished";
    if (cancelled) *cancelled = finished.takeFirst().at(1).toBool();
    // The view the task's continuation asked for is built in the background too.
    if (window_->sceneBuilder()->busy()) {
      QSignalSpy idle(window_->sceneBuilder(), &SceneBuilder::idle);
      if (!idle.wait(kWaitMs)) return ::testing::AssertionFailure() << "the view was never built";
    }
    return ::testing::AssertionSuccess();
  }
  ::testing::AssertionResult openSession() {
    auto result = runTask([&] { window_->openPath(QString::fromStdString(widgets_test::sessionDir().string())); });
    if (!result) return result;
    if (!window_->document())
      return ::testing::AssertionFailure() << "not opened: " << window_->lastError().toStdString();
    return ::testing::AssertionSuccess();
  }
  // Error dialogs are window-modal and non-blocking (open()): find them among the window's children.
  std::vector<QMessageBox*> dialogs() const {
    std::vector<QMessageBox*> out;
    for (QMessageBox* box : window_->findChildren<QMessageBox*>())
      if (box->isVisible()) out.push_back(box);
    return out;
  }
  void closeDialogs() {
    if (!window_) return;
    for (QMessageBox* box : dialogs()) box->close();
    QApplication::processEvents();
  }
  // acceptMerge(false) on a proposal the gate passed: it must start the task without asking. Should it ask
  // anyway (a modal question that would block the test), a timer closes the question and the call fails.
  ::testing::AssertionResult acceptUnforced() {
    if (!window_->pendingMerge()) return ::testing::AssertionFailure() << "no pending merge";
    if (!window_->pendingMerge()->registration.accepted)
      return ::testing::AssertionFailure()
             << "the quality gate rejected the merge: " << window_->pendingMerge()->registration.rejection_reason;
    bool asked = false;
    QTimer guard;
    guard.setInterval(200);
    QObject::connect(&guard, &QTimer::timeout, [&] {
      if (QWidget* modal = QApplication::activeModalWidget()) {
        asked = true;
        modal->close();
      }
    });
    guard.start();
    ::testing::AssertionResult result = runTask([&] { window_->acceptMerge(false); });
    guard.stop();
    if (asked) return ::testing::AssertionFailure() << "acceptMerge asked before accepting a merge the gate passed";
    return result;
  }
  // The document's run of `method` made again with the window's default parameters: the run the window made.
  std::shared_ptr<const PipelineResult> rerun(LocalizationMethod method) const {
    PipelineSettings settings = ParametersPanel().settings();
    settings.method = method;
    Result<std::shared_ptr<const PipelineResult>> r = runMethod(*window_->document(), settings);
    EXPECT_TRUE(r) << r.message();
    return r ? *r : nullptr;
  }
  static fs::path outputDir() {
    const fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / "main-window";
    fs::create_directories(dir);
    return dir;
  }

  std::unique_ptr<MainWindow> window_;
};

// The window opens on TILAM's global map: the map of the run made again with its default parameters, point for
// point, and a map of the scans that run merged (each point's line is the scan it came from; no scan gives more
// points than it has, every merged scan gives some, no other scan any).
TEST_F(MainWindowTest, OpensASessionAndShowsItsMap) {
  ASSERT_TRUE(openSession());
  EXPECT_TRUE(window_->document()->isSession());
  ASSERT_EQ(window_->sceneView()->scenes().size(), 1u);
  const inspector::Scene& shown = window_->sceneView()->scenes().front();
  const std::shared_ptr<const PipelineResult> tilam = rerun(LocalizationMethod::Tilam);
  ASSERT_NE(tilam, nullptr);
  ASSERT_EQ(shown.clouds.size(), 1u);
  const PointCloud& map = shown.clouds.front().cloud;
  ASSERT_FALSE(map.empty());
  EXPECT_EQ(map.points, tilam->map_W.points);
  EXPECT_EQ(map.label, tilam->map_W.label);
  EXPECT_EQ(shown.numPoints(), tilam->map_W.size());

  const Session& session = *widgets_test::session();
  ASSERT_EQ(map.line.size(), map.size());
  std::vector<std::size_t> from(session.scans.size(), 0);
  for (const std::int32_t k : map.line) {
    ASSERT_TRUE(k >= 0 && static_cast<std::size_t>(k) < from.size()) << k;
    ++from[k];
  }
  int merged = 0;
  for (const ScanOutcome& s : tilam->scans) {
    const std::size_t k = static_cast<std::size_t>(s.scan_index);
    ASSERT_LT(k, from.size());
    EXPECT_LE(from[k], session.scans[k].cloud_L.size()) << "scan " << k;
    if (s.merged) {
      ++merged;
      EXPECT_GT(from[k], 0u) << "merged scan " << k << " gave the map no point";
    } else {
      EXPECT_EQ(from[k], 0u) << "scan " << k << " is not merged but is in the map";
    }
  }
  EXPECT_GE(merged, 2);
  EXPECT_NE(shown.title.find(std::to_string(merged) + " scans"), std::string::npos) << shown.title;
  EXPECT_TRUE(dialogs().empty());
}

// The toolbar's Terrain box colours the terrain view: choosing sigma rebuilds the shown terrain view with the
// sigma layer, slope again with the slope; on another view it waits for the terrain view.
TEST_F(MainWindowTest, TerrainColouringBoxSwitchesTheTerrainViewBetweenSlopeAndSigma) {
  ASSERT_TRUE(openSession());
  auto* box = window_->findChild<QComboBox*>(QStringLiteral("terrain-coloring"));
  ASSERT_NE(box, nullptr);
  ASSERT_EQ(box->count(), 2);
  const auto waitForView = [&]() -> ::testing::AssertionResult {
    if (!window_->sceneBuilder()->busy()) return ::testing::AssertionSuccess();
    QSignalSpy idle(window_->sceneBuilder(), &SceneBuilder::idle);
    if (!idle.wait(kWaitMs)) return ::testing::AssertionFailure() << "the view was never built";
    return ::testing::AssertionSuccess();
  };
  const auto surfaceTitle = [&]() -> std::string {
    const auto& scenes = window_->sceneView()->scenes();
    if (scenes.empty() || scenes.front().surfaces.empty()) return "no surface";
    return scenes.front().surfaces.front().value_title;
  };
  window_->showView(inspector::ViewKind::Terrain, 0);
  ASSERT_TRUE(waitForView());
  EXPECT_EQ(surfaceTitle(), "slope (deg)");
  const int sigma = box->findData(static_cast<int>(inspector::TerrainColoring::Sigma));
  ASSERT_GE(sigma, 0);
  box->setCurrentIndex(sigma);
  emit box->activated(sigma);
  ASSERT_TRUE(waitForView());
  EXPECT_EQ(surfaceTitle(), "sigma (m, log)");
  EXPECT_TRUE(window_->sceneView()->scenes().front().surfaces.front().log_scale);
  EXPECT_EQ(window_->model().view().terrain_coloring, inspector::TerrainColoring::Sigma);
  const int slope = box->findData(static_cast<int>(inspector::TerrainColoring::Slope));
  box->setCurrentIndex(slope);
  emit box->activated(slope);
  ASSERT_TRUE(waitForView());
  EXPECT_EQ(surfaceTitle(), "slope (deg)");
  EXPECT_TRUE(dialogs().empty());
}

TEST_F(MainWindowTest, MergeNextScanProposesThenAcceptAddsItToTheMap) {
  ASSERT_TRUE(openSession());
  ASSERT_TRUE(runTask([&] { window_->mergeNextScan(); }));
  ASSERT_TRUE(window_->pendingMerge()) << window_->lastError().toStdString();
  const MergeProposal proposal = *window_->pendingMerge();
  EXPECT_EQ(proposal.source_scan, 1) << "the interactive map starts with scan 0 only";
  EXPECT_EQ(window_->sceneView()->scenes().size(), 2u) << "before and after, side by side";
  ASSERT_TRUE(window_->interactiveMap());
  const std::size_t before = window_->interactiveMap()->mergedScans().size();
  // ICP landed on the simulator's pose of the scan (the map's frame is the truth's: scan 0 at its true pose),
  // so the gate passes on its merit: accepted without forcing.
  const Eigen::Isometry3d error =
      groundTruthScanPose(*window_->document()->session, 1)->inverse() * proposal.T_W_B_after;
  EXPECT_LT(error.translation().norm(), 0.03);
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.3);

  ASSERT_TRUE(acceptUnforced());
  EXPECT_TRUE(dialogs().empty()) << window_->lastError().toStdString();
  EXPECT_FALSE(window_->pendingMerge());
  ASSERT_TRUE(window_->interactiveMap());
  EXPECT_EQ(window_->interactiveMap()->mergedScans().size(), before + 1);
  EXPECT_TRUE(window_->interactiveMap()->isMerged(1));
  EXPECT_TRUE(window_->interactiveMap()->pose(1).isApprox(proposal.T_W_B_after));
  EXPECT_EQ(window_->sceneView()->scenes().size(), 1u) << "back to the map";
}

TEST_F(MainWindowTest, RejectLeavesTheMapAsItWas) {
  ASSERT_TRUE(openSession());
  ASSERT_TRUE(runTask([&] { window_->mergeNextScan(); }));
  ASSERT_TRUE(window_->pendingMerge());
  const std::uint64_t state = window_->interactiveMap()->stateId();
  const std::size_t merged = window_->interactiveMap()->mergedScans().size();
  window_->rejectMerge();
  EXPECT_FALSE(window_->pendingMerge());
  EXPECT_EQ(window_->interactiveMap()->stateId(), state);
  EXPECT_EQ(window_->interactiveMap()->mergedScans().size(), merged);
  EXPECT_FALSE(window_->interactiveMap()->isMerged(1));
}

TEST_F(MainWindowTest, UndoTakesBackTheLastAcceptedMerge) {
  ASSERT_TRUE(openSession());
  ASSERT_TRUE(runTask([&] { window_->mergeNextScan(); }));
  const std::uint64_t state = window_->interactiveMap()->stateId();
  const Eigen::Isometry3d pose = window_->interactiveMap()->pose(1);
  ASSERT_TRUE(acceptUnforced());
  ASSERT_TRUE(window_->interactiveMap()->isMerged(1));
  window_->undoMerge();
  EXPECT_FALSE(window_->interactiveMap()->isMerged(1));
  EXPECT_EQ(window_->interactiveMap()->stateId(), state);
  EXPECT_TRUE(window_->interactiveMap()->pose(1).isApprox(pose, 0.0));
  EXPECT_EQ(window_->interactiveMap()->undoDepth(), 0u);
}

TEST_F(MainWindowTest, CancelledMergeLeavesNoProposalAndNoDialog) {
  ASSERT_TRUE(openSession());
  bool cancelled = false;
  ASSERT_TRUE(runTask(
      [&] {
        window_->mergeNextScan();
        window_->tasks()->cancel();
      },
      &cancelled));
  EXPECT_TRUE(cancelled);
  EXPECT_FALSE(window_->pendingMerge());
  EXPECT_TRUE(dialogs().empty()) << "a cancel is not an error";
}

// The merge runs off the GUI thread: mergeNextScan returns at once with the work still running
// (task_runner_test.cpp proves the runner's jobs run while the GUI thread's event loop goes on).
TEST_F(MainWindowTest, MergeReturnsAtOnceAndFinishesInTheBackground) {
  ASSERT_TRUE(openSession());
  bool started_busy = false;
  ASSERT_TRUE(runTask([&] {
    window_->mergeNextScan();
    started_busy = window_->tasks()->busy();
  }));
  EXPECT_TRUE(started_busy) << "mergeNextScan returned before the work was done";
  EXPECT_TRUE(window_->pendingMerge());
}

TEST_F(MainWindowTest, TruncatedCloudFileShowsADialogNamingItAndKeepsTheSession) {
  ASSERT_TRUE(openSession());
  const InspectorDocument* open = window_->document();
  PointCloud cloud;
  for (int i = 0; i < 2000; ++i) cloud.points.emplace_back(0.01 * i, 0.0, 0.0);
  const fs::path pcd = outputDir() / "truncated.pcd";
  ASSERT_TRUE(writePointCloud(pcd, cloud));
  fs::resize_file(pcd, fs::file_size(pcd) / 2);
  ASSERT_TRUE(runTask([&] { window_->openPath(QString::fromStdString(pcd.string())); }));
  ASSERT_EQ(dialogs().size(), 1u);
  EXPECT_NE(dialogs().front()->text().toStdString().find(pcd.string()), std::string::npos)
      << dialogs().front()->text().toStdString();
  EXPECT_EQ(window_->document(), open) << "the open session stays";
}

TEST_F(MainWindowTest, MissingPathAndNonSessionDirectoryGiveDialogs) {
  const fs::path missing = outputDir() / "does-not-exist.pcd";
  ASSERT_TRUE(runTask([&] { window_->openPath(QString::fromStdString(missing.string())); }));
  ASSERT_EQ(dialogs().size(), 1u);
  EXPECT_NE(window_->lastError().toStdString().find(missing.string()), std::string::npos);
  closeDialogs();
  const fs::path empty = outputDir() / "empty-dir";
  fs::create_directories(empty);
  ASSERT_TRUE(runTask([&] { window_->openPath(QString::fromStdString(empty.string())); }));
  ASSERT_EQ(dialogs().size(), 1u);
  EXPECT_NE(window_->lastError().toStdString().find("session.json"), std::string::npos);
  EXPECT_EQ(window_->document(), nullptr);
}

// The exports read back with io's readers equal what they came from: the TILAM run the window shows (made
// again here from the same document and parameters) and, after a merge, the interactive map.
void expectSameCloud(const PointCloud& read, const PointCloud& written) {
  ASSERT_EQ(read.size(), written.size());
  ASSERT_EQ(read.label, written.label) << "the ground field";
  ASSERT_EQ(read.line, written.line) << "the scan index";
  ASSERT_EQ(read.intensity, written.intensity);
  for (std::size_t i = 0; i < read.size(); ++i)  // x y z are written as F4
    ASSERT_EQ(read.points[i], written.points[i].cast<float>().cast<double>()) << "point " << i;
}

TEST_F(MainWindowTest, ExportsMapAndTrajectoryThatReadBack) {
  ASSERT_TRUE(openSession());
  const std::shared_ptr<const PipelineResult> tilam = rerun(LocalizationMethod::Tilam);
  ASSERT_TRUE(tilam);
  const fs::path map = outputDir() / "map.pcd";
  const fs::path tum = outputDir() / "trajectory.tum";
  ASSERT_TRUE(runTask([&] { window_->exportMap(QString::fromStdString(map.string())); }));
  ASSERT_TRUE(runTask([&] { window_->exportTrajectory(QString::fromStdString(tum.string())); }));
  EXPECT_TRUE(dialogs().empty()) << window_->lastError().toStdString();

  Result<LoadedCloud> read = readPointCloud(map);
  ASSERT_TRUE(read) << read.message();
  ASSERT_GT(tilam->map_W.size(), 10000u);
  expectSameCloud(read->cloud, tilam->map_W);

  Result<Trajectory> poses = readTum(tum);
  ASSERT_TRUE(poses) << poses.message();
  ASSERT_EQ(poses->size(), tilam->trajectory.size());
  for (std::size_t k = 0; k < poses->size(); ++k) {
    const StampedPose& a = (*poses)[k];
    const StampedPose& b = tilam->trajectory[k];
    ASSERT_EQ(a.t_s, b.t_s) << "pose " << k;
    ASSERT_EQ(a.T_W_B.translation(), b.T_W_B.translation()) << "pose " << k;
    ASSERT_LT((a.T_W_B.linear() - b.T_W_B.linear()).norm(), 1e-12) << "pose " << k;
  }
}

TEST_F(MainWindowTest, ExportAfterAMergeWritesTheInteractiveMap) {
  ASSERT_TRUE(openSession());
  ASSERT_TRUE(runTask([&] { window_->mergeNextScan(); }));
  ASSERT_TRUE(acceptUnforced());
  ASSERT_TRUE(window_->interactiveMap());
  ASSERT_TRUE(window_->interactiveMap()->isMerged(1));
  const PointCloud merged = window_->interactiveMap()->map();
  const fs::path map = outputDir() / "interactive-map.pcd";
  ASSERT_TRUE(runTask([&] { window_->exportMap(QString::fromStdString(map.string())); }));
  EXPECT_TRUE(dialogs().empty()) << window_->lastError().toStdString();
  Result<LoadedCloud> read = readPointCloud(map);
  ASSERT_TRUE(read) << read.message();
  expectSameCloud(read->cloud, merged);
  EXPECT_NE(std::find(merged.line.begin(), merged.line.end(), 1), merged.line.end()) << "scan 1 is in it";
}

TEST_F(MainWindowTest, FailedExportSaysWhyAndKeepsTheExistingFile) {
  ASSERT_TRUE(openSession());
  const fs::path target = outputDir() / "keep.xyz";
  { std::ofstream(target) << "1 2 3\n"; }
  // An unknown extension fails before anything is written; the existing file with the same stem stays.
  const fs::path bad = outputDir() / "keep.unknown";
  ASSERT_TRUE(runTask([&] { window_->exportMap(QString::fromStdString(bad.string())); }));
  ASSERT_EQ(dialogs().size(), 1u);
  EXPECT_NE(window_->lastError().toStdString().find(bad.string()), std::string::npos)
      << window_->lastError().toStdString();
  EXPECT_FALSE(fs::exists(bad));
  std::ifstream in(target);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "1 2 3");
}

// The Merge panel shows what the model decides: its buttons follow MergeSession::controls, its label the
// session's text.
TEST_F(MainWindowTest, MergePanelFollowsTheModel) {
  auto* panel = window_->findChild<MergePanel*>();
  ASSERT_NE(panel, nullptr);
  const auto button = [&](const char* text) -> QPushButton* {
    for (QPushButton* b : panel->findChildren<QPushButton*>())
      if (b->text() == QLatin1String(text)) return b;
    ADD_FAILURE() << "no button " << text;
    return nullptr;
  };
  const auto expectControls = [&](const inspector::MergeControls& c) {
    EXPECT_EQ(button("Next scan into the map")->isEnabled(), c.propose);
    EXPECT_EQ(button("Merge scan into target")->isEnabled(), c.propose);
    EXPECT_EQ(button("Accept")->isEnabled(), c.accept);
    EXPECT_EQ(button("Reject")->isEnabled(), c.reject);
    EXPECT_EQ(button("Undo last merge")->isEnabled(), c.undo);
    EXPECT_EQ(panel->statusText().toStdString(), window_->model().merge().statusText());
  };
  expectControls(inspector::MergeControls{});
  ASSERT_TRUE(openSession());
  expectControls({true, false, false, false});
  ASSERT_TRUE(runTask([&] { window_->mergeNextScan(); }));
  expectControls({false, true, true, false});
  ASSERT_TRUE(acceptUnforced());
  expectControls({true, false, false, true});
  EXPECT_EQ(panel->statusText(), QStringLiteral("Scan 1 merged. 2 scans in the map."));
}

TEST_F(MainWindowTest, MergesAnyScanOntoAnotherScan) {
  ASSERT_TRUE(openSession());
  ASSERT_TRUE(runTask([&] { window_->mergeScans(3, 2); }));
  ASSERT_TRUE(window_->pendingMerge()) << window_->lastError().toStdString();
  EXPECT_EQ(window_->pendingMerge()->source_scan, 3);
  EXPECT_EQ(window_->pendingMerge()->target_scan, 2);
  EXPECT_TRUE(window_->pendingMerge()->registration.accepted) << window_->pendingMerge()->registration.rejection_reason;
  // Onto itself is refused with a dialog, and the pending proposal stays.
  window_->rejectMerge();
  ASSERT_TRUE(runTask([&] { window_->mergeScans(2, 2); }));
  EXPECT_FALSE(window_->pendingMerge());
  ASSERT_EQ(dialogs().size(), 1u);
}

TEST(ParametersPanel, SettingsRoundTripThroughTheFields) {
  ASSERT_TRUE(widgets_test::ensureApplication());
  ParametersPanel panel;
  PipelineSettings s;
  s.ground.limit_dz_m = 0.25;
  s.ground.limit_slope = 0.7;
  s.terrain = TerrainModelKind::Paper;
  s.terrain_update = false;
  s.ekf.terrain_update_spacing_m = 1.5;
  s.ekf_noise_from_session = false;
  s.ekf.attitude_noise_rad = 0.5 * M_PI / 180.0;
  s.ekf.slip_fraction = 0.05;
  s.registration.metric = RegistrationMetric::PointToPlane;
  s.registration.voxel_size_m = 0.3;
  s.registration.max_correspondence_m = 2.0;
  s.map_voxel_m = 0.1;  // not on the panel: kept as given
  panel.setSettings(s);
  const PipelineSettings back = panel.settings();
  EXPECT_EQ(back.ground.limit_dz_m, 0.25);
  EXPECT_EQ(back.ground.limit_slope, 0.7);
  EXPECT_EQ(back.terrain, TerrainModelKind::Paper);
  EXPECT_FALSE(back.terrain_update);
  EXPECT_EQ(back.ekf.terrain_update_spacing_m, 1.5);
  EXPECT_FALSE(back.ekf_noise_from_session);
  EXPECT_NEAR(back.ekf.attitude_noise_rad, s.ekf.attitude_noise_rad, 1e-9);
  EXPECT_EQ(back.ekf.slip_fraction, 0.05);
  EXPECT_EQ(back.registration.metric, RegistrationMetric::PointToPlane);
  EXPECT_EQ(back.registration.voxel_size_m, 0.3);
  EXPECT_EQ(back.registration.max_correspondence_m, 2.0);
  EXPECT_EQ(back.map_voxel_m, 0.1);
}

// A spin box rounds to its decimals: the default terrain angle floor, 0.004 rad, shows as 0.23 deg. Reading the
// panel back must give the exact settings it was given (the window runs the methods with them), and an edited
// field its shown value.
TEST(ParametersPanel, FieldsThatRoundKeepTheExactValueUntilEdited) {
  ASSERT_TRUE(widgets_test::ensureApplication());
  ParametersPanel panel;
  const PipelineSettings defaults;
  const PipelineSettings back = panel.settings();
  EXPECT_EQ(back.ekf.terrain_min_angle_sigma_rad, defaults.ekf.terrain_min_angle_sigma_rad);
  EXPECT_EQ(back.ekf.attitude_noise_rad, defaults.ekf.attitude_noise_rad);
  EXPECT_EQ(back.ground.limit_dz_m, defaults.ground.limit_dz_m);
  EXPECT_EQ(back.ground.limit_slope, defaults.ground.limit_slope);
  EXPECT_EQ(back.ekf.slip_fraction, defaults.ekf.slip_fraction);
  EXPECT_EQ(back.registration.voxel_size_m, defaults.registration.voxel_size_m);
  EXPECT_EQ(back.registration.max_correspondence_m, defaults.registration.max_correspondence_m);

  QDoubleSpinBox* floor = nullptr;
  for (QDoubleSpinBox* box : panel.findChildren<QDoubleSpinBox*>())
    if (box->toolTip().contains("pitch and roll")) floor = box;
  ASSERT_NE(floor, nullptr);
  floor->setValue(0.5);
  EXPECT_DOUBLE_EQ(panel.settings().ekf.terrain_min_angle_sigma_rad, 0.5 * M_PI / 180.0);
}

// A session processed by `tilam process` (its three results/<method>/ written from the same runs) opens its
// stored results: the log says so, no method ran; Re-run then runs all three.
TEST_F(MainWindowTest, ProcessedSessionOpensStoredResultsAndReRunRunsAllThree) {
  const fs::path dir = outputDir() / "processed";
  fs::remove_all(dir);
  fs::copy(widgets_test::sessionDir(), dir, fs::copy_options::recursive);
  for (const auto& [method, run] : widgets_test::runs())
    ASSERT_TRUE(
        writeRunResults(runResultsDirectory(dir, toString(method)), *run, makeReport(*widgets_test::session(), *run))
            .ok());
  ASSERT_TRUE(runTask([&] { window_->openPath(QString::fromStdString(dir.string())); }));
  ASSERT_TRUE(window_->document()) << window_->lastError().toStdString();
  const auto* log = window_->findChild<QPlainTextEdit*>();
  ASSERT_NE(log, nullptr);
  EXPECT_TRUE(log->toPlainText().contains("opened stored results (tilam, icp-slam, odometry) written "))
      << log->toPlainText().toStdString();
  for (const auto& [method, origin] : window_->model().origins()) EXPECT_TRUE(origin.stored) << toString(method);
  EXPECT_EQ(window_->model().run(LocalizationMethod::Tilam)->map_W.size(),
            widgets_test::runs().at(LocalizationMethod::Tilam)->map_W.size());

  QPushButton* rerun = nullptr;
  for (QPushButton* b : window_->findChildren<QPushButton*>())
    if (b->text() == "Re-run") rerun = b;
  ASSERT_NE(rerun, nullptr);
  ASSERT_TRUE(runTask([&] { rerun->click(); }));
  for (const auto& [method, origin] : window_->model().origins()) EXPECT_FALSE(origin.stored) << toString(method);
  EXPECT_TRUE(log->toPlainText().contains("re-run done"));
}

}  // namespace
}  // namespace tilam::widgets

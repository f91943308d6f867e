// The inspector model without a display: what the window decides (merge controls, the Merge panel's text, the
// merge state machine, which data an export writes), checked against the simulator's ground truth and by reading
// the written files back with io's readers.
#include "tilam/inspector/inspector_model.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "model_test_env.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/tum.h"

namespace tilam::inspector {
namespace {

namespace fs = std::filesystem;

fs::path outputDir() {
  const fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / "inspector-model";
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

OpenedDocument simulated() {
  return {std::make_shared<const InspectorDocument>(inspector_test::document()), inspector_test::runs(), {}};
}

template <class T>
T expectValue(std::variant<T, Refusal> v) {
  if (const Refusal* r = std::get_if<Refusal>(&v)) ADD_FAILURE() << r->title << ": " << r->message;
  return std::get<T>(std::move(v));
}

// Proposes `source` against `target` through the whole job cycle, as MergeController does.
::testing::AssertionResult propose(InspectorModel& model, int source, int target,
                                   const PipelineSettings& settings = {}) {
  auto prepared = model.merge().prepareProposal(model.sharedDocument(), model.runs(), settings, source, target);
  if (const Refusal* r = std::get_if<Refusal>(&prepared))
    return ::testing::AssertionFailure() << "refused: " << r->title << ": " << r->message;
  const ProposalJob job = std::get<ProposalJob>(prepared);
  Result<ProposalOutcome> outcome = MergeSession::runProposal(job);
  if (!outcome) return ::testing::AssertionFailure() << outcome.message();
  if (std::optional<Refusal> r = model.merge().setProposal(job, std::move(*outcome)))
    return ::testing::AssertionFailure() << "not set: " << r->message;
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult accept(InspectorModel& model, bool force) {
  auto prepared = model.merge().prepareAccept(force);
  if (const Refusal* r = std::get_if<Refusal>(&prepared))
    return ::testing::AssertionFailure() << "refused: " << r->title << ": " << r->message;
  const AcceptJob job = std::get<AcceptJob>(prepared);
  Result<MapBuilder> accepted = MergeSession::runAccept(job);
  if (!accepted) return ::testing::AssertionFailure() << accepted.message();
  if (std::optional<Refusal> r = model.merge().setAccepted(job, std::move(*accepted)))
    return ::testing::AssertionFailure() << "not set: " << r->message;
  return ::testing::AssertionSuccess();
}

// Oracle: the simulator's pose of the scan. The interactive map's frame is the truth's (scan 0 at its true pose).
void expectAtTruePose(const Eigen::Isometry3d& T_W_B, int scan) {
  const Eigen::Isometry3d error = groundTruthScanPose(*inspector_test::session(), scan)->inverse() * T_W_B;
  EXPECT_LT(error.translation().norm(), 0.03) << "scan " << scan;
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.3) << "scan " << scan;
}

TEST(MergeSession, ProposeThenAcceptThenUndoFollowsTheGroundTruth) {
  InspectorModel model;
  model.open(simulated());
  EXPECT_EQ(model.merge().statusText(), "No merge pending.");
  EXPECT_EQ(model.merge().controls(model.document(), false), (MergeControls{true, false, false, false}));

  ASSERT_TRUE(propose(model, -1, -1));
  ASSERT_TRUE(model.merge().pending());
  const MergeProposal proposal = *model.merge().pending();
  EXPECT_EQ(proposal.source_scan, 1) << "the interactive map starts with scan 0 only";
  EXPECT_EQ(proposal.target_scan, -1);
  ASSERT_TRUE(proposal.registration.accepted) << proposal.registration.rejection_reason;
  expectAtTruePose(proposal.T_W_B_after, 1);
  EXPECT_EQ(model.merge().statusText(), MergeSession::proposalText(proposal));
  EXPECT_NE(model.merge().statusText().find("Scan 1 into the map: converged"), std::string::npos)
      << model.merge().statusText();
  EXPECT_NE(model.merge().statusText().find("accepted by the quality gate"), std::string::npos);
  EXPECT_EQ(model.merge().controls(model.document(), false), (MergeControls{false, true, true, false}));
  EXPECT_EQ(model.merge().controls(model.document(), true), MergeControls{}) << "nothing while work runs";
  EXPECT_FALSE(model.merge().acceptNeedsForce());
  EXPECT_FALSE(model.merge().undo()) << "no undo while a proposal is pending";

  const std::uint64_t before = model.merge().builder()->stateId();
  const Eigen::Isometry3d pose_before = model.merge().builder()->pose(1);
  ASSERT_TRUE(accept(model, false));
  EXPECT_FALSE(model.merge().pending());
  const MapBuilder& map = *model.merge().builder();
  EXPECT_TRUE(map.isMerged(1));
  EXPECT_EQ(map.mergedScans().size(), 2u);
  EXPECT_TRUE(map.pose(1).isApprox(proposal.T_W_B_after));
  EXPECT_EQ(model.merge().statusText(), "Scan 1 merged. 2 scans in the map.");
  EXPECT_EQ(model.merge().controls(model.document(), false), (MergeControls{true, false, false, true}));

  ASSERT_TRUE(model.merge().undo());
  EXPECT_FALSE(model.merge().builder()->isMerged(1));
  EXPECT_EQ(model.merge().builder()->stateId(), before);
  EXPECT_TRUE(model.merge().builder()->pose(1).isApprox(pose_before, 0.0));
  EXPECT_EQ(model.merge().statusText(), "Last merge undone. 1 scans in the map.");
  EXPECT_FALSE(model.merge().undo()) << "nothing left to undo";
  EXPECT_EQ(model.merge().controls(model.document(), false), (MergeControls{true, false, false, false}));
}

TEST(MergeSession, RejectLeavesTheMapAsItWas) {
  InspectorModel model;
  model.open(simulated());
  ASSERT_TRUE(propose(model, 3, 2));
  EXPECT_EQ(model.merge().pending()->source_scan, 3);
  EXPECT_EQ(model.merge().pending()->target_scan, 2);
  // Oracle: the true pose of scan 3 relative to scan 2, where the map holds scan 2 now.
  const Session& session = *inspector_test::session();
  const Eigen::Isometry3d icp = model.merge().builder()->pose(2).inverse() * model.merge().pending()->T_W_B_after;
  const Eigen::Isometry3d truth = groundTruthScanPose(session, 2)->inverse() * *groundTruthScanPose(session, 3);
  const Eigen::Isometry3d error = truth.inverse() * icp;
  EXPECT_LT(error.translation().norm(), 0.05);
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, 0.5);
  const std::uint64_t state = model.merge().builder()->stateId();
  ASSERT_TRUE(model.merge().reject());
  EXPECT_FALSE(model.merge().pending());
  EXPECT_EQ(model.merge().builder()->stateId(), state);
  EXPECT_FALSE(model.merge().builder()->isMerged(3));
  EXPECT_EQ(model.merge().statusText(), "Merge rejected; the map is unchanged.");
  EXPECT_FALSE(model.merge().reject()) << "nothing pending any more";
}

TEST(MergeSession, RefusesWhatTheWindowMustNotStart) {
  InspectorModel model;
  const auto none = model.merge().prepareProposal(nullptr, {}, {}, -1, -1);
  ASSERT_TRUE(std::holds_alternative<Refusal>(none));
  EXPECT_EQ(std::get<Refusal>(none).message, "Open a session first.");
  EXPECT_EQ(model.merge().controls(nullptr, false), MergeControls{});

  model.open(simulated());
  OpenedDocument no_tilam = simulated();
  no_tilam.runs.erase(LocalizationMethod::Tilam);
  const auto without_run = model.merge().prepareProposal(no_tilam.document, no_tilam.runs, {}, -1, -1);
  ASSERT_TRUE(std::holds_alternative<Refusal>(without_run));
  EXPECT_NE(std::get<Refusal>(without_run).message.find("no TILAM run"), std::string::npos);

  ASSERT_TRUE(propose(model, -1, -1));
  const auto second = model.merge().prepareProposal(model.sharedDocument(), model.runs(), {}, 2, -1);
  ASSERT_TRUE(std::holds_alternative<Refusal>(second));
  EXPECT_EQ(std::get<Refusal>(second).title, "A merge is pending");

  // A proposal onto its own scan is an error of the job, and the pending proposal stays.
  ASSERT_TRUE(model.merge().reject());
  auto self = model.merge().prepareProposal(model.sharedDocument(), model.runs(), {}, 2, 2);
  EXPECT_FALSE(MergeSession::runProposal(std::get<ProposalJob>(self)));

  // A cloud file has one scan: nothing to merge.
  auto cloud = std::make_shared<InspectorDocument>();
  cloud->cloud.points.emplace_back(0.0, 0.0, 0.0);
  EXPECT_FALSE(model.merge().controls(cloud.get(), false).propose);
}

TEST(MergeSession, StaleProposalIsRefused) {
  InspectorModel model;
  model.open(simulated());
  ASSERT_TRUE(propose(model, -1, -1));
  const MergeProposal first = *model.merge().pending();
  // A second proposal computed from the same state (scan 2 against the map), kept aside.
  ASSERT_TRUE(model.merge().reject());
  auto prepared = model.merge().prepareProposal(model.sharedDocument(), model.runs(), {}, 2, -1);
  const ProposalJob aside_job = std::get<ProposalJob>(prepared);
  Result<ProposalOutcome> aside = MergeSession::runProposal(aside_job);
  ASSERT_TRUE(aside) << aside.message();

  ASSERT_TRUE(propose(model, 1, -1));
  ASSERT_TRUE(accept(model, false));
  const std::uint64_t state = model.merge().builder()->stateId();

  // Its map changed since: the session refuses to make it pending ...
  const std::optional<Refusal> refused = model.merge().setProposal(aside_job, *aside);
  ASSERT_TRUE(refused);
  EXPECT_FALSE(model.merge().pending());
  EXPECT_EQ(model.merge().builder()->stateId(), state);
  // ... and the map itself refuses to accept a proposal of another state, forced or not.
  for (bool force : {false, true}) {
    Result<MapBuilder> stale = MergeSession::runAccept({*model.merge().builder(), first, force});
    EXPECT_FALSE(stale) << "force " << force;
  }
  EXPECT_TRUE(model.merge().builder()->isMerged(1));
  EXPECT_FALSE(model.merge().builder()->isMerged(2));
}

TEST(MergeSession, ARejectedProposalIsAcceptedOnlyWhenForced) {
  InspectorModel model;
  model.open(simulated());
  PipelineSettings strict;
  strict.registration.max_rms_m = 1e-4;  // below the sampling distance: the gate rejects every registration
  ASSERT_TRUE(propose(model, -1, -1, strict));
  const MergeProposal proposal = *model.merge().pending();
  ASSERT_FALSE(proposal.registration.accepted);
  expectAtTruePose(proposal.T_W_B_after, 1);  // ICP found the pose; only the gate says no
  EXPECT_NE(model.merge().statusText().find("rejected: "), std::string::npos) << model.merge().statusText();
  EXPECT_TRUE(model.merge().acceptNeedsForce());

  const auto unforced = model.merge().prepareAccept(false);
  ASSERT_TRUE(std::holds_alternative<Refusal>(unforced));
  EXPECT_EQ(std::get<Refusal>(unforced).title, "Accept a rejected merge?");
  EXPECT_FALSE(MergeSession::runAccept({*model.merge().builder(), proposal, false})) << "the builder refuses too";
  EXPECT_TRUE(model.merge().pending()) << "still pending";

  ASSERT_TRUE(accept(model, true));
  EXPECT_TRUE(model.merge().builder()->isMerged(1));
  EXPECT_TRUE(model.merge().builder()->pose(1).isApprox(proposal.T_W_B_after));
}

TEST(InspectorModel, OpeningADocumentForgetsTheMergeSession) {
  InspectorModel model;
  model.open(simulated());
  ASSERT_TRUE(propose(model, -1, -1));
  model.setShowingInteractiveMap(true);
  model.open(simulated());
  EXPECT_FALSE(model.merge().pending());
  EXPECT_FALSE(model.merge().builder());
  EXPECT_FALSE(model.showingInteractiveMap());
  EXPECT_EQ(model.merge().statusText(), "No merge pending.");
}

TEST(InspectorModel, MergeViewProposesTheScanItNamesFromScanOne) {
  EXPECT_EQ(InspectorModel::mergeViewSource(-1), -1);
  EXPECT_EQ(InspectorModel::mergeViewSource(0), -1) << "scan 0 is the map's start";
  EXPECT_EQ(InspectorModel::mergeViewSource(1), 1);
  EXPECT_EQ(InspectorModel::mergeViewSource(4), 4);
}

TEST(InspectorModel, RerunNeedsASessionAndValidParameters) {
  InspectorModel model;
  EXPECT_TRUE(std::holds_alternative<Refusal>(model.prepareRerun({})));
  model.open(simulated());
  EXPECT_TRUE(std::holds_alternative<std::shared_ptr<const InspectorDocument>>(model.prepareRerun({})));
  PipelineSettings bad;
  bad.registration.voxel_size_m = -1.0;
  const auto refused = model.prepareRerun(bad);
  ASSERT_TRUE(std::holds_alternative<Refusal>(refused));
  EXPECT_EQ(std::get<Refusal>(refused).title, "Invalid parameters");
  EXPECT_NE(std::get<Refusal>(refused).message.find("voxel_size_m"), std::string::npos)
      << std::get<Refusal>(refused).message;
}

TEST(OpenAndRun, ErrorsNameThePath) {
  const fs::path missing = outputDir() / "does-not-exist.pcd";
  const auto opened = openAndRun(missing, {});
  ASSERT_TRUE(std::holds_alternative<Refusal>(opened));
  EXPECT_EQ(std::get<Refusal>(opened).title, "Cannot open " + missing.string());
  EXPECT_NE(std::get<Refusal>(opened).message.find(missing.string()), std::string::npos);
  const fs::path empty = outputDir() / "empty-dir";
  fs::create_directories(empty);
  const auto not_session = openAndRun(empty, {});
  ASSERT_TRUE(std::holds_alternative<Refusal>(not_session));
  EXPECT_NE(std::get<Refusal>(not_session).message.find("session.json"), std::string::npos);
}

// The session on disk opens to the simulated session and runs the three methods as runMethod does.
TEST(OpenAndRun, SessionDirectoryRunsEveryMethodWithProgressToTheEnd) {
  double last = -1.0;
  bool monotonic = true;
  const auto opened = openAndRun(inspector_test::sessionDir(), {}, [&](double f, std::string_view) {
    monotonic = monotonic && f >= last - 1e-12 && f <= 1.0 + 1e-12;
    last = f;
    return true;
  });
  const OpenedDocument doc = expectValue(opened);
  ASSERT_TRUE(doc.document && doc.document->isSession());
  EXPECT_EQ(doc.document->numScans(), inspector_test::session()->scans.size());
  ASSERT_EQ(doc.runs.size(), 3u);
  EXPECT_TRUE(monotonic);
  EXPECT_GT(last, 0.9);
  for (const auto& [method, run] : inspector_test::runs())
    EXPECT_EQ(doc.runs.at(method)->trajectory.size(), run->trajectory.size()) << toString(method);
}

void expectSameCloud(const PointCloud& read, const PointCloud& written) {
  ASSERT_EQ(read.size(), written.size());
  ASSERT_EQ(read.label, written.label) << "the ground field";
  ASSERT_EQ(read.line, written.line) << "the scan index";
  ASSERT_EQ(read.intensity, written.intensity);
  for (std::size_t i = 0; i < read.size(); ++i)  // x y z are written as F4
    ASSERT_EQ(read.points[i], written.points[i].cast<float>().cast<double>()) << "point " << i;
}

TEST(ExportJobs, MapIsTheShownRunsOrTheInteractiveMapAndReadsBack) {
  InspectorModel model;
  EXPECT_TRUE(std::holds_alternative<Refusal>(model.mapExport(outputDir() / "none.pcd", LocalizationMethod::Tilam)));
  model.open(simulated());
  const fs::path run_map = outputDir() / "run-map.pcd";
  const ExportJob job = expectValue(model.mapExport(run_map, LocalizationMethod::IcpSlam));
  ASSERT_TRUE(job.run({})) << "write";
  Result<LoadedCloud> read = readPointCloud(run_map);
  ASSERT_TRUE(read) << read.message();
  expectSameCloud(read->cloud, inspector_test::runs().at(LocalizationMethod::IcpSlam)->map_W);
  EXPECT_EQ(job.done_message, "wrote " + run_map.string() + " (" + std::to_string(read->cloud.size()) + " points)");

  ASSERT_TRUE(propose(model, -1, -1));
  ASSERT_TRUE(accept(model, false));
  model.setShowingInteractiveMap(true);
  const fs::path interactive = outputDir() / "interactive-map.pcd";
  ASSERT_TRUE(expectValue(model.mapExport(interactive, LocalizationMethod::IcpSlam)).run({}));
  read = readPointCloud(interactive);
  ASSERT_TRUE(read) << read.message();
  expectSameCloud(read->cloud, model.merge().builder()->map());
}

TEST(ExportJobs, TrajectoryReadsBackAndAnUnknownFormatIsRefusedBeforeWriting) {
  InspectorModel model;
  model.open(simulated());
  const fs::path tum = outputDir() / "trajectory.tum";
  ASSERT_TRUE(expectValue(model.trajectoryExport(tum, LocalizationMethod::Tilam)).run({}));
  Result<Trajectory> poses = readTum(tum);
  ASSERT_TRUE(poses) << poses.message();
  const Trajectory& truth = inspector_test::runs().at(LocalizationMethod::Tilam)->trajectory;
  ASSERT_EQ(poses->size(), truth.size());
  for (std::size_t k = 0; k < poses->size(); ++k) {
    ASSERT_EQ((*poses)[k].t_s, truth[k].t_s) << "pose " << k;
    ASSERT_EQ((*poses)[k].T_W_B.translation(), truth[k].T_W_B.translation()) << "pose " << k;
  }
  const fs::path bad = outputDir() / "trajectory.unknown";
  const auto refused = model.trajectoryExport(bad, LocalizationMethod::Tilam);
  ASSERT_TRUE(std::holds_alternative<Refusal>(refused));
  EXPECT_NE(std::get<Refusal>(refused).message.find(bad.string()), std::string::npos);
  EXPECT_FALSE(fs::exists(bad));
}

TEST(ExportJobs, TerrainOfTheShownScanReadsBackAndAFailedWriteKeepsTheOldFile) {
  InspectorModel model;
  model.open(simulated());
  const PipelineResult& tilam = *inspector_test::runs().at(LocalizationMethod::Tilam);
  ASSERT_FALSE(tilam.terrain_models.empty());
  const TerrainSnapshot& last = tilam.terrain_models.back();
  ASSERT_TRUE(last.surface) << "the default settings fit surface models (JSON, two PNGs and a GeoTIFF)";
  ViewRequest view;
  view.view = ViewKind::Terrain;
  view.scan = last.scan_index;
  model.setView(view);
  const fs::path json = outputDir() / "terrain.json";
  ASSERT_TRUE(expectValue(model.terrainExport(json)).run({}));
  Result<std::shared_ptr<const TerrainModel>> read = readTerrainModel(json);
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(std::string((*read)->kind()), std::string(last.model().kind()));
  EXPECT_TRUE(fs::exists(outputDir() / "terrain.tif"));

  // The height image cannot be written (a directory holds its name): the export fails and the JSON written
  // before is byte for byte what it was.
  const std::string before = slurp(json);
  const fs::path blocked = terrainImagePaths(json).height_png;
  fs::remove(blocked);
  fs::create_directories(blocked / "occupied");
  const ExportJob again = expectValue(model.terrainExport(json));
  EXPECT_FALSE(again.run({}));
  EXPECT_EQ(slurp(json), before);
  fs::remove_all(blocked);
}

TEST(ExportJobs, ReportLinksItsFiguresAndNeedsARun) {
  InspectorModel model;
  EXPECT_FALSE(model.canExportReport(LocalizationMethod::Tilam));
  model.open(simulated());
  ASSERT_TRUE(model.canExportReport(LocalizationMethod::Tilam));
  const fs::path md = outputDir() / "report.md";
  const ExportJob job = expectValue(
      model.reportExport(md, LocalizationMethod::Tilam, outputDir() / "report-profile.png", "report-view.png"));
  ASSERT_TRUE(job.run({}));
  const std::string text = slurp(md);
  EXPECT_NE(text.find("## Figures"), std::string::npos);
  EXPECT_NE(text.find("(report-profile.png)"), std::string::npos);
  EXPECT_NE(text.find("(report-view.png)"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------------------
// Opening a processed session: stored results instead of runs.

namespace stored_results {

// A copy of the simulated session with results/<method>/ written from inspector_test::runs(), as `tilam process`
// writes them.
fs::path processedCopy(const std::string& name) {
  const fs::path dir = outputDir() / ("processed-" + name);
  fs::remove_all(dir);
  fs::copy(inspector_test::sessionDir(), dir, fs::copy_options::recursive);
  for (const auto& [method, run] : inspector_test::runs()) {
    const Status s =
        writeRunResults(runResultsDirectory(dir, toString(method)), *run, makeReport(*inspector_test::session(), *run));
    EXPECT_TRUE(s.ok()) << s.message();
  }
  return dir;
}

struct Opened {
  OpenedDocument doc;
  std::vector<std::string> steps;  // every progress step
  bool ran(LocalizationMethod m) const {
    const std::string localization = std::string(toString(m)) + ": localization";
    for (const std::string& s : steps)
      if (s == localization) return true;
    return false;
  }
};

Opened open(const fs::path& dir, const PipelineSettings& settings = {}, bool use_stored = true) {
  Opened o;
  o.doc = expectValue(openAndRun(
      dir, settings,
      [&](double, std::string_view step) {
        o.steps.emplace_back(step);
        return true;
      },
      use_stored));
  return o;
}

// The stored run is the run: its poses, scans, map and terrain models (the map at map.pcd's float precision).
void expectSameRun(const PipelineResult& stored, const PipelineResult& run) {
  ASSERT_EQ(stored.trajectory.size(), run.trajectory.size());
  for (std::size_t i = 0; i < run.trajectory.size(); ++i)
    ASSERT_EQ(stored.trajectory[i].T_W_B.translation(), run.trajectory[i].T_W_B.translation()) << i;
  ASSERT_EQ(stored.scans.size(), run.scans.size());
  for (std::size_t i = 0; i < run.scans.size(); ++i) {
    EXPECT_EQ(stored.scans[i].used, run.scans[i].used) << i;
    EXPECT_EQ(stored.scans[i].merged, run.scans[i].merged) << i;
    EXPECT_EQ(stored.scans[i].T_W_B.matrix(), run.scans[i].T_W_B.matrix()) << i;
    EXPECT_EQ(stored.scans[i].T_W_B_prior.matrix(), run.scans[i].T_W_B_prior.matrix()) << i;
    EXPECT_EQ(stored.scans[i].registration.has_value(), run.scans[i].registration.has_value()) << i;
  }
  ASSERT_EQ(stored.map_W.size(), run.map_W.size());
  EXPECT_EQ(stored.map_W.label, run.map_W.label);
  EXPECT_EQ(stored.map_W.line, run.map_W.line);
  ASSERT_EQ(stored.terrain_models.size(), run.terrain_models.size());
  for (std::size_t i = 0; i < run.terrain_models.size(); ++i)
    EXPECT_EQ(stored.terrain_models[i].scan_index, run.terrain_models[i].scan_index);
}

TEST(OpenStoredResults, ProcessedSessionOpensItsRunsWithoutRunningThePipeline) {
  const fs::path dir = processedCopy("all");
  const Opened o = open(dir);
  ASSERT_EQ(o.doc.runs.size(), 3u);
  ASSERT_EQ(o.doc.origins.size(), 3u);
  for (LocalizationMethod m : kInspectorMethods) {
    SCOPED_TRACE(toString(m));
    EXPECT_FALSE(o.ran(m));
    const RunOrigin& origin = o.doc.origins.at(m);
    EXPECT_TRUE(origin.stored) << origin.reason;
    EXPECT_EQ(origin.variant, toString(m));
    EXPECT_EQ(origin.directory, dir / "results" / toString(m));
    EXPECT_NE(origin.written_utc.find(" UTC"), std::string::npos) << origin.written_utc;
    expectSameRun(*o.doc.runs.at(m), *inspector_test::runs().at(m));
  }
  for (const std::string& step : o.steps) EXPECT_EQ(step.find("localization"), std::string::npos) << step;
  const std::string line = describeOrigins(o.doc.origins);
  EXPECT_EQ(line.rfind("opened stored results (tilam, icp-slam, odometry) written ", 0), 0u) << line;
  EXPECT_EQ(line.find("ran"), std::string::npos) << line;

  // The model says so until a re-run replaces the runs.
  InspectorModel model;
  model.open(o.doc);
  EXPECT_TRUE(model.origins().at(LocalizationMethod::Tilam).stored);
  model.setRuns(inspector_test::runs());
  for (const auto& [method, origin] : model.origins()) EXPECT_FALSE(origin.stored) << toString(method);
}

TEST(OpenStoredResults, AMethodWithoutStoredResultsIsRun) {
  const fs::path dir = processedCopy("no-odometry");
  fs::remove_all(dir / "results" / "odometry");
  const Opened o = open(dir);
  ASSERT_EQ(o.doc.runs.size(), 3u);
  EXPECT_TRUE(o.doc.origins.at(LocalizationMethod::Tilam).stored);
  EXPECT_TRUE(o.doc.origins.at(LocalizationMethod::IcpSlam).stored);
  EXPECT_FALSE(o.doc.origins.at(LocalizationMethod::Odometry).stored);
  EXPECT_EQ(o.doc.origins.at(LocalizationMethod::Odometry).reason, "no results/odometry");
  EXPECT_FALSE(o.ran(LocalizationMethod::Tilam));
  EXPECT_TRUE(o.ran(LocalizationMethod::Odometry));
  EXPECT_EQ(o.doc.runs.at(LocalizationMethod::Odometry)->trajectory.size(),
            inspector_test::runs().at(LocalizationMethod::Odometry)->trajectory.size());
  const std::string line = describeOrigins(o.doc.origins);
  EXPECT_NE(line.find("opened stored results (tilam, icp-slam)"), std::string::npos) << line;
  EXPECT_NE(line.find("; ran odometry (no results/odometry)"), std::string::npos) << line;
}

TEST(OpenStoredResults, CorruptedResultsAreRunWithTheReason) {
  const fs::path dir = processedCopy("corrupted");
  const fs::path map = dir / "results" / "tilam" / "map.pcd";
  const std::string text = slurp(map);
  std::ofstream(map, std::ios::binary | std::ios::trunc) << text.substr(0, text.size() / 2);
  const Opened o = open(dir);
  const RunOrigin& origin = o.doc.origins.at(LocalizationMethod::Tilam);
  EXPECT_FALSE(origin.stored);
  EXPECT_NE(origin.reason.find("results/tilam unreadable: "), std::string::npos) << origin.reason;
  EXPECT_NE(origin.reason.find(map.string()), std::string::npos) << origin.reason;
  EXPECT_TRUE(o.ran(LocalizationMethod::Tilam));
  EXPECT_FALSE(o.ran(LocalizationMethod::IcpSlam));
  EXPECT_EQ(o.doc.runs.at(LocalizationMethod::Tilam)->trajectory.size(),
            inspector_test::runs().at(LocalizationMethod::Tilam)->trajectory.size());
  EXPECT_NE(describeOrigins(o.doc.origins).find("ran tilam (results/tilam unreadable: "), std::string::npos);
}

TEST(OpenStoredResults, StaleOrOtherSettingsAreRunWithTheReason) {
  const fs::path dir = processedCopy("stale");
  const fs::path report = dir / "results" / "icp-slam" / "report.json";
  fs::last_write_time(dir / "session.json", fs::last_write_time(report) + std::chrono::seconds(10));
  const Opened stale = open(dir);
  EXPECT_FALSE(stale.doc.origins.at(LocalizationMethod::IcpSlam).stored);
  EXPECT_NE(stale.doc.origins.at(LocalizationMethod::IcpSlam).reason.find("stale"), std::string::npos)
      << stale.doc.origins.at(LocalizationMethod::IcpSlam).reason;
  EXPECT_TRUE(stale.ran(LocalizationMethod::IcpSlam));

  const fs::path other = processedCopy("other-settings");
  PipelineSettings settings;
  settings.map_voxel_m = 0.1;
  const Opened o = open(other, settings);
  for (LocalizationMethod m : kInspectorMethods) {
    SCOPED_TRACE(toString(m));
    const RunOrigin& origin = o.doc.origins.at(m);
    EXPECT_FALSE(origin.stored);
    EXPECT_NE(origin.reason.find("has other settings: map_voxel_m 0.05 there, 0.1 here"), std::string::npos)
        << origin.reason;
    EXPECT_TRUE(o.ran(m));
  }
}

TEST(OpenStoredResults, UseStoredFalseRunsEveryMethod) {
  const fs::path dir = processedCopy("forced");
  const Opened o = open(dir, {}, false);
  for (LocalizationMethod m : kInspectorMethods) {
    EXPECT_FALSE(o.doc.origins.at(m).stored);
    EXPECT_TRUE(o.ran(m)) << toString(m);
  }
}

}  // namespace stored_results

}  // namespace
}  // namespace tilam::inspector

#include "tilam/io/session_store.h"

#include <gtest/gtest.h>

#include "io_test_util.h"
#include "tilam/io/csv_logs.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;
using test::freshDir;
using test::lineOf;
using test::listDir;
using test::readText;
using test::readTree;
using test::writeText;

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "in: " << (text)

// A written fixture session; its session.json text for editing.
class SessionStore : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = freshDir();
    dir_ = root_ / "s1";
    session_ = test::makeSession(41);
    const Status s = writeSession(dir_, session_);
    ASSERT_TRUE(s) << s.message();
    manifest_path_ = dir_ / "session.json";
    manifest_text_ = readText(manifest_path_);
  }
  // Replaces the first `from` in session.json by `to` and returns the resulting read error.
  std::string manifestErrorAfter(const std::string& from, const std::string& to) {
    std::string text = manifest_text_;
    const std::size_t pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos == std::string::npos) return {};
    text.replace(pos, from.size(), to);
    writeText(manifest_path_, text);
    auto m = readSessionManifest(dir_);
    EXPECT_FALSE(m);
    return m ? std::string() : m.message();
  }
  std::string at(std::size_t line) const { return manifest_path_.string() + ":" + std::to_string(line) + ": "; }

  fs::path root_, dir_, manifest_path_;
  Session session_;
  std::string manifest_text_;
};

void expectSameManifest(const SessionManifest& a, const SessionManifest& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source.generator, b.source.generator);
  EXPECT_EQ(a.source.scenario, b.source.scenario);
  EXPECT_EQ(a.source.seed, b.source.seed);
  ASSERT_EQ(a.source.conditions.has_value(), b.source.conditions.has_value());
  if (a.source.conditions) {
    EXPECT_EQ(a.source.conditions->relief, b.source.conditions->relief);
    EXPECT_EQ(a.source.conditions->slip_model, b.source.conditions->slip_model);
  }
  EXPECT_EQ(a.robot.footprint_length_m, b.robot.footprint_length_m);
  EXPECT_EQ(a.robot.footprint_width_m, b.robot.footprint_width_m);
  EXPECT_EQ(a.robot.T_B_L.matrix(), b.robot.T_B_L.matrix());
  const LaserSensor &l = a.laser, &k = b.laser;
  EXPECT_EQ(l.model, k.model);
  EXPECT_EQ(l.convention, k.convention);
  EXPECT_EQ(l.range_min_m, k.range_min_m);
  EXPECT_EQ(l.range_max_m, k.range_max_m);
  EXPECT_EQ(l.range_resolution_m, k.range_resolution_m);
  EXPECT_EQ(l.range_noise_m, k.range_noise_m);
  EXPECT_EQ(l.beam_min_deg, k.beam_min_deg);
  EXPECT_EQ(l.beam_max_deg, k.beam_max_deg);
  EXPECT_EQ(l.beam_step_deg, k.beam_step_deg);
  EXPECT_EQ(l.turntable_min_deg, k.turntable_min_deg);
  EXPECT_EQ(l.turntable_max_deg, k.turntable_max_deg);
  EXPECT_EQ(l.turntable_step_deg, k.turntable_step_deg);
  EXPECT_EQ(l.line_rate_hz, k.line_rate_hz);
  EXPECT_EQ(a.imu.model, b.imu.model);
  EXPECT_EQ(a.imu.rate_hz, b.imu.rate_hz);
  EXPECT_EQ(a.imu.attitude_noise_rad, b.imu.attitude_noise_rad);
  EXPECT_EQ(a.imu.rate_noise_rad_s, b.imu.rate_noise_rad_s);
  EXPECT_EQ(a.imu.rate_bias_rad_s, b.imu.rate_bias_rad_s);
  EXPECT_EQ(a.odometry.model, b.odometry.model);
  EXPECT_EQ(a.odometry.rate_hz, b.odometry.rate_hz);
  EXPECT_EQ(a.odometry.speed_noise_m_s, b.odometry.speed_noise_m_s);
  EXPECT_EQ(a.odometry.slip_fraction, b.odometry.slip_fraction);
  EXPECT_EQ(a.nominal_speed_m_s, b.nominal_speed_m_s);
  EXPECT_EQ(a.planned_path_W, b.planned_path_W);
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t i = 0; i < a.scans.size(); ++i) {
    EXPECT_EQ(a.scans[i].index, b.scans[i].index);
    EXPECT_EQ(a.scans[i].t_s, b.scans[i].t_s);
    EXPECT_EQ(a.scans[i].duration_s, b.scans[i].duration_s);
    EXPECT_EQ(a.scans[i].file, b.scans[i].file);
    EXPECT_EQ(a.scans[i].num_points, b.scans[i].num_points);
  }
  EXPECT_EQ(a.has_imu, b.has_imu);
  EXPECT_EQ(a.has_odometry, b.has_odometry);
  EXPECT_EQ(a.has_ground_truth, b.has_ground_truth);
  EXPECT_EQ(a.has_markers, b.has_markers);
}

TEST_F(SessionStore, RoundTripIsExact) {
  auto back = readSession(dir_);
  ASSERT_TRUE(back) << back.message();
  SessionManifest expected = session_.manifest;  // plus what the writer fills in from the data
  for (std::size_t i = 0; i < expected.scans.size(); ++i) {
    expected.scans[i].index = static_cast<int>(i);
    expected.scans[i].file = sessionScanFileName(i);
    expected.scans[i].num_points = session_.scans[i].cloud_L.size();
  }
  expected.has_imu = expected.has_odometry = expected.has_ground_truth = expected.has_markers = true;
  expectSameManifest(back->manifest, expected);

  ASSERT_EQ(back->scans.size(), session_.scans.size());
  for (std::size_t i = 0; i < session_.scans.size(); ++i) test::expectSameScan(session_.scans[i], back->scans[i]);
  ASSERT_EQ(back->imu.size(), session_.imu.size());
  for (std::size_t i = 0; i < session_.imu.size(); ++i) {
    EXPECT_EQ(back->imu[i].t_s, session_.imu[i].t_s);
    EXPECT_EQ(back->imu[i].attitude.yaw_rad, session_.imu[i].attitude.yaw_rad);
    EXPECT_EQ(back->imu[i].attitude.pitch_rad, session_.imu[i].attitude.pitch_rad);
    EXPECT_EQ(back->imu[i].attitude.roll_rad, session_.imu[i].attitude.roll_rad);
    EXPECT_EQ(back->imu[i].rate_B_rad_s, session_.imu[i].rate_B_rad_s);
  }
  ASSERT_EQ(back->odometry.size(), session_.odometry.size());
  for (std::size_t i = 0; i < session_.odometry.size(); ++i) {
    EXPECT_EQ(back->odometry[i].t_s, session_.odometry[i].t_s);
    EXPECT_EQ(back->odometry[i].speed_m_s, session_.odometry[i].speed_m_s);
  }
  ASSERT_EQ(back->ground_truth.size(), session_.ground_truth.size());
  for (std::size_t i = 0; i < session_.ground_truth.size(); ++i) {
    EXPECT_EQ(back->ground_truth[i].t_s, session_.ground_truth[i].t_s);
    EXPECT_EQ(back->ground_truth[i].T_W_B.translation(), session_.ground_truth[i].T_W_B.translation());
    EXPECT_TRUE(back->ground_truth[i].T_W_B.linear().isApprox(session_.ground_truth[i].T_W_B.linear(), 1e-14));
  }
  ASSERT_EQ(back->markers.size(), session_.markers.size());
  for (std::size_t i = 0; i < session_.markers.size(); ++i) {
    EXPECT_EQ(back->markers[i].t_s, session_.markers[i].t_s);
    EXPECT_EQ(back->markers[i].position_W, session_.markers[i].position_W);
  }
}

TEST_F(SessionStore, WritingTheSameSessionTwiceGivesIdenticalBytes) {
  ASSERT_TRUE(writeSession(root_ / "s2", test::makeSession(41)));
  const auto a = readTree(dir_), b = readTree(root_ / "s2");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.size(), 8u);  // session.json, 3 scans, 4 logs
}

TEST_F(SessionStore, LayoutHasDocumentedNamesAndReadableManifest) {
  EXPECT_EQ(listDir(dir_), (std::vector<std::string>{"ground_truth.csv", "imu.csv", "markers.csv", "odom.csv", "scans",
                                                     "session.json"}));
  EXPECT_EQ(listDir(dir_ / "scans"), (std::vector<std::string>{"000.pcd", "001.pcd", "002.pcd"}));
  EXPECT_HAS(manifest_text_, "{\n  \"format\": \"tilam-session\",\n  \"format_version\": 1,\n");
  EXPECT_HAS(manifest_text_, "\"units\": {\"length\": \"m\", \"angle\": \"rad\", \"time\": \"s\"}");
  EXPECT_HAS(manifest_text_, "\"convention\": \"paper-text\"");
  EXPECT_HAS(manifest_text_,
             "\"logs\": {\"imu\": \"imu.csv\", \"odometry\": \"odom.csv\", \"ground_truth\": "
             "\"ground_truth.csv\", \"markers\": \"markers.csv\"}");
  EXPECT_HAS(manifest_text_, "\"file\": \"scans/001.pcd\", \"points\": 57}");
  EXPECT_HAS(manifest_text_, "\"T_B_L\": [\n      [");
  EXPECT_EQ(manifest_text_.back(), '\n');
  // Nothing but the session is left next to it.
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, WriterDerivesFileNamesCountsAndLogFlagsFromTheData) {
  Session s = test::makeSession(42);
  s.manifest.scans[1].file = "../../etc/passwd";
  s.manifest.scans[1].num_points = 999;
  s.manifest.scans[2].index = 17;
  s.manifest.has_imu = false;
  s.markers.clear();
  s.manifest.has_markers = true;
  ASSERT_TRUE(writeSession(root_ / "derived", s));
  auto m = readSessionManifest(root_ / "derived");
  ASSERT_TRUE(m) << m.message();
  EXPECT_EQ(m->scans[1].file, "scans/001.pcd");
  EXPECT_EQ(m->scans[1].num_points, s.scans[1].cloud_L.size());
  EXPECT_EQ(m->scans[2].index, 2);
  EXPECT_TRUE(m->has_imu);
  EXPECT_FALSE(m->has_markers);
  EXPECT_FALSE(fs::exists(root_ / "derived" / "markers.csv"));
}

TEST_F(SessionStore, ManifestWithTooFewScanRecordsIsAnError) {
  Session s = test::makeSession(43);
  s.manifest.scans.pop_back();
  const Status st = writeSession(root_ / "bad", s);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.message(), (root_ / "bad").string() + ": the session has 3 scans but its manifest lists 2");
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, ExistingDirectoryIsRefusedWithoutOverwrite) {
  const auto before = readTree(dir_);
  const Status s = writeSession(dir_, test::makeSession(44));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), dir_.string() + " exists; pass overwrite (--force) to replace it");
  EXPECT_EQ(readTree(dir_), before);
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, OverwriteReplacesTheSessionCompletely) {
  writeText(dir_ / "stale.txt", "from the old session");
  Session other = test::makeSession(45);
  other.scans.pop_back();
  other.manifest.scans.pop_back();
  other.markers.clear();
  ASSERT_TRUE(writeSession(dir_, other, SessionWriteOptions{true}));
  ASSERT_TRUE(writeSession(root_ / "expected", other));
  EXPECT_EQ(readTree(dir_), readTree(root_ / "expected"));
  EXPECT_EQ(listDir(root_), (std::vector<std::string>{"expected", "s1"}));  // no temp or old copies left
}

TEST_F(SessionStore, OverwriteAcceptsAnEmptyDirectory) {
  fs::create_directory(root_ / "empty");
  ASSERT_TRUE(writeSession(root_ / "empty", session_, SessionWriteOptions{true}));
  EXPECT_EQ(readTree(root_ / "empty"), readTree(dir_));
}

TEST_F(SessionStore, OverwriteRefusesADirectoryThatIsNotASession) {
  fs::create_directory(root_ / "photos");
  writeText(root_ / "photos" / "cat.jpg", "meow");
  const Status s = writeSession(root_ / "photos", session_, SessionWriteOptions{true});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), (root_ / "photos").string() +
                             " exists and is neither a session (no session.json) nor an empty directory; refusing to "
                             "replace it");
  EXPECT_EQ(readText(root_ / "photos" / "cat.jpg"), "meow");
}

TEST_F(SessionStore, OverwriteRefusesARegularFile) {
  writeText(root_ / "file", "data");
  const Status s = writeSession(root_ / "file", session_, SessionWriteOptions{true});
  ASSERT_FALSE(s);
  EXPECT_EQ(readText(root_ / "file"), "data");
}

TEST_F(SessionStore, FailedOverwriteLeavesTheOldSessionUntouched) {
  const auto before = readTree(dir_);
  Session bad = test::makeSession(46);
  bad.odometry[10].t_s = bad.odometry[9].t_s;  // the log writer refuses repeated times
  const Status s = writeSession(dir_, bad, SessionWriteOptions{true});
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), "sample 10: t ");
  EXPECT_EQ(readTree(dir_), before);
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, InvalidScanIsNamedAndNothingIsWritten) {
  Session bad = test::makeSession(47);
  bad.scans[1].cloud_L.points[5].z() = std::numeric_limits<double>::infinity();
  const Status s = writeSession(root_ / "bad", bad);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), (root_ / "bad").string() + ": scans[1]: scan: point cloud: point 5");
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, CreatesMissingParentDirectories) {
  ASSERT_TRUE(writeSession(root_ / "a" / "b" / "s", session_));
  EXPECT_TRUE(fs::exists(root_ / "a" / "b" / "s" / "session.json"));
}

TEST_F(SessionStore, CancelledWriteLeavesNothingBehind) {
  int calls = 0;
  const Status s =
      writeSession(root_ / "cancelled", session_, {}, [&](double, std::string_view) { return ++calls < 3; });
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "cancelled");
  EXPECT_EQ(listDir(root_), std::vector<std::string>{"s1"});
}

TEST_F(SessionStore, CancelledReadReturnsCancelled) {
  auto s = readSession(dir_, [](double fraction, std::string_view) { return fraction < 0.3; });
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), "cancelled");
}

TEST_F(SessionStore, ProgressRisesToOne) {
  std::vector<double> fractions;
  auto s = readSession(dir_, [&](double fraction, std::string_view) {
    fractions.push_back(fraction);
    return true;
  });
  ASSERT_TRUE(s) << s.message();
  ASSERT_EQ(fractions.size(), 3u + 4u + 1u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_EQ(fractions.front(), 0.0);
  EXPECT_EQ(fractions.back(), 1.0);
}

TEST_F(SessionStore, TruncatedManifestNamesFileLineAndColumn) {
  // Cut after a complete line: the parser runs out of input at the start of the next line.
  const std::size_t cut = manifest_text_.find(",\n", manifest_text_.size() / 2) + 2;
  const std::size_t next_line = lineOf(manifest_text_.substr(0, cut) + "@", "@");
  writeText(manifest_path_, manifest_text_.substr(0, cut));
  auto m = readSessionManifest(dir_);
  ASSERT_FALSE(m);
  EXPECT_HAS(m.message(), manifest_path_.string() + ":" + std::to_string(next_line) + ":1: syntax error");
  EXPECT_HAS(m.message(), "unexpected end of input");
}

TEST_F(SessionStore, ManifestCutInsideAStringIsACleanError) {
  const std::size_t cut = manifest_text_.find("\"beam_step_deg\"") + 4;
  writeText(manifest_path_, manifest_text_.substr(0, cut));
  auto m = readSessionManifest(dir_);
  ASSERT_FALSE(m);
  EXPECT_HAS(m.message(),
             manifest_path_.string() + ":" + std::to_string(lineOf(manifest_text_, "\"beam_step_deg\"")) + ":");
  EXPECT_HAS(m.message(), "missing closing quote");
}

TEST_F(SessionStore, EmptyManifestIsAnError) {
  writeText(manifest_path_, "");
  auto m = readSessionManifest(dir_);
  ASSERT_FALSE(m);
  EXPECT_HAS(m.message(), manifest_path_.string() + ":1:1: syntax error");
}

TEST_F(SessionStore, SyntaxErrorGivesLineAndColumn) {
  const std::size_t line = lineOf(manifest_text_, "\"nominal_speed_m_s\"");
  const std::string message = manifestErrorAfter("\"nominal_speed_m_s\": ", "\"nominal_speed_m_s\": tru");
  // The column is the one after "tru" where the parser gave up: 2 (indent) + 21 (key and ": ") + 4.
  EXPECT_HAS(message, manifest_path_.string() + ":" + std::to_string(line) + ":27: syntax error while parsing value");
}

TEST_F(SessionStore, WrongFormatVersionSaysFoundAndSupported) {
  const std::string message = manifestErrorAfter("\"format_version\": 1", "\"format_version\": 2");
  EXPECT_EQ(message, at(3) + "format_version is 2; this build reads tilam-session version 1 only");
}

TEST_F(SessionStore, MissingFormatVersionIsAnError) {
  const std::string message = manifestErrorAfter("\"format_version\": 1,", "");
  EXPECT_EQ(message, at(1) + "missing key 'format_version'; this build reads tilam-session version 1");
}

TEST_F(SessionStore, OtherFormatIsNotASession) {
  const std::string message = manifestErrorAfter("\"tilam-session\"", "\"rosbag\"");
  EXPECT_EQ(message, at(2) + "format: expected \"tilam-session\", found string \"rosbag\"");
}

TEST_F(SessionStore, MissingUnitsIsAnError) {
  const std::string units = "  \"units\": {\"length\": \"m\", \"angle\": \"rad\", \"time\": \"s\"},\n";
  const std::string message = manifestErrorAfter(units, "");
  EXPECT_EQ(message, at(1) + "missing key 'units'");
}

TEST_F(SessionStore, OtherUnitsAreAnError) {
  const std::string message = manifestErrorAfter("\"angle\": \"rad\"", "\"angle\": \"deg\"");
  EXPECT_EQ(message, at(lineOf(manifest_text_, "\"units\"")) + "units.angle: expected \"rad\", found string \"deg\"");
}

TEST_F(SessionStore, MissingEulerConventionIsAnError) {
  const std::size_t line = lineOf(manifest_text_, "\"conventions\"");
  const std::size_t from = manifest_text_.find("\"euler\"");
  const std::size_t to = manifest_text_.find("\"pitch\"");
  const std::string message = manifestErrorAfter(manifest_text_.substr(from, to - from), "");
  EXPECT_EQ(message, at(line) + "conventions: missing key 'euler'");
}

TEST_F(SessionStore, WrongTypeNamesPathLineAndWhatWasFound) {
  const std::string key = "\"footprint_width_m\": 0.41";
  const std::size_t line = lineOf(manifest_text_, key);
  const std::string message = manifestErrorAfter(key, "\"footprint_width_m\": \"abc\"");
  EXPECT_EQ(message, at(line) + "robot.footprint_width_m: expected a number, found string \"abc\"");
}

TEST_F(SessionStore, WrongTypeInsideScanListNamesElement) {
  const std::string key = "\"points\": 57";
  const std::size_t line = lineOf(manifest_text_, key);
  const std::string message = manifestErrorAfter(key, "\"points\": -57");
  EXPECT_EQ(message, at(line) + "scans[1].points: expected a non-negative integer, found number -57");
}

TEST_F(SessionStore, MalformedTransformNamesRow) {
  const std::string message = manifestErrorAfter("[0.0, 0.0, 0.0, 1.0]", "[0.0, 0.0, 0.0, 2.0]");
  EXPECT_HAS(message, "robot.T_B_L[3]: the last row of a homogeneous transform must be [0, 0, 0, 1]");
  EXPECT_HAS(message, at(lineOf(manifest_text_, "[0.0, 0.0, 0.0, 1.0]")));
}

TEST_F(SessionStore, UnknownKeyIsAnError) {
  const std::string message = manifestErrorAfter("\"footprint_width_m\"", "\"footprint_widht_m\"");
  EXPECT_HAS(message, at(lineOf(manifest_text_, "\"footprint_width_m\"")) + "unknown key 'footprint_widht_m' in robot");
}

TEST_F(SessionStore, UnknownSlipModelIsNamed) {
  const std::string message = manifestErrorAfter("\"slip_model\": \"", "\"slip_model\": \"sand-");
  EXPECT_HAS(message, "source.conditions.slip_model is 'sand-");
  EXPECT_HAS(message, "expected constant or slope");
}

TEST_F(SessionStore, SessionsWithoutSimulatedConditionsRead) {
  // Real sessions, and those written before the conditions were recorded, have none.
  const std::size_t from = manifest_text_.rfind(',', manifest_text_.find("\"conditions\""));
  ASSERT_NE(from, std::string::npos) << manifest_text_;
  const std::size_t to = manifest_text_.find('}', from);
  std::string text = manifest_text_;
  text.erase(from, to + 1 - from);
  writeText(manifest_path_, text);
  auto m = readSessionManifest(dir_);
  ASSERT_TRUE(m) << m.message();
  EXPECT_FALSE(m->source.conditions);
  EXPECT_EQ(m->source.scenario, "unit");
}

TEST_F(SessionStore, DuplicateKeyIsAnError) {
  const std::string message =
      manifestErrorAfter("\"nominal_speed_m_s\"", "\"name\": \"twice\",\n  \"nominal_speed_m_s\"");
  EXPECT_HAS(message, at(lineOf(manifest_text_, "\"nominal_speed_m_s\"")) + "duplicate key 'name'");
}

TEST_F(SessionStore, UnknownScanConventionIsNamed) {
  const std::string message = manifestErrorAfter("\"paper-text\"", "\"paper-txt\"");
  EXPECT_HAS(message, at(lineOf(manifest_text_, "\"paper-text\"")) +
                          "laser.convention: unknown scan angle convention 'paper-txt'");
}

TEST_F(SessionStore, ValidationErrorIsPrefixedWithFileName) {
  const std::string message = manifestErrorAfter("\"footprint_width_m\": 0.41", "\"footprint_width_m\": -0.41");
  EXPECT_HAS(message, manifest_path_.string() + ": robot: footprint_width_m must be a positive number");
}

TEST_F(SessionStore, MissingManifestNamesFile) {
  fs::remove(manifest_path_);
  auto m = readSessionManifest(dir_);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.message(), manifest_path_.string() + ": cannot open: No such file or directory");
}

TEST_F(SessionStore, ScanWithOtherPointCountThanManifestIsNamed) {
  std::string text = manifest_text_;
  text.replace(text.find("\"points\": 57"), 12, "\"points\": 58");
  writeText(manifest_path_, text);
  auto m = readSessionManifest(dir_);  // the manifest itself is fine ...
  ASSERT_TRUE(m) << m.message();
  auto scan = readSessionScan(dir_, *m, 1);  // ... the scan does not match it
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(),
            (dir_ / "scans/001.pcd").string() + ": has 57 points, session.json lists 58 (scans[1].points)");
}

TEST_F(SessionStore, ReadSessionScanOutOfRangeThrows) {
  auto m = readSessionManifest(dir_);
  ASSERT_TRUE(m) << m.message();
  EXPECT_THROW((void)readSessionScan(dir_, *m, 3), std::out_of_range);
}

TEST_F(SessionStore, MissingListedLogNamesFile) {
  fs::remove(dir_ / "odom.csv");
  auto s = readSession(dir_);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), (dir_ / "odom.csv").string() + ": cannot open: No such file or directory");
}

TEST_F(SessionStore, SummaryCountsEverything) {
  auto summary = summarizeSession(dir_);
  ASSERT_TRUE(summary) << summary.message();
  EXPECT_EQ(summary->num_scans, 3u);
  EXPECT_EQ(summary->total_points, 120u + 57u + 33u);
  ASSERT_EQ(summary->scans.size(), 3u);
  EXPECT_EQ(summary->scans[1].num_points, 57u);
  EXPECT_FALSE(summary->scans[1].has_raw);
  EXPECT_TRUE(summary->scans[0].has_raw);
  EXPECT_TRUE(summary->scans[0].has_labels);
  EXPECT_EQ(summary->scans[2].t_s, session_.manifest.scans[2].t_s);
  EXPECT_EQ(summary->num_imu_samples, session_.imu.size());
  EXPECT_EQ(summary->num_odometry_samples, session_.odometry.size());
  EXPECT_EQ(summary->num_ground_truth_poses, session_.ground_truth.size());
  EXPECT_EQ(summary->num_markers, session_.markers.size());
  // Oracle: the extremes of every time in the fixture.
  const ScanRecord& last = session_.manifest.scans.back();
  EXPECT_EQ(summary->start_s, std::min(session_.imu.front().t_s, session_.ground_truth.front().t_s));
  EXPECT_EQ(summary->end_s, last.t_s + last.duration_s);
  EXPECT_EQ(summary->duration_s, summary->end_s - summary->start_s);
  ASSERT_TRUE(summary->ground_truth_path_length_m.has_value());
  EXPECT_NEAR(*summary->ground_truth_path_length_m, pathLength(session_.ground_truth), 1e-12);
  double planned = 0.0;
  for (std::size_t i = 1; i < session_.manifest.planned_path_W.size(); ++i)
    planned += (session_.manifest.planned_path_W[i] - session_.manifest.planned_path_W[i - 1]).norm();
  EXPECT_DOUBLE_EQ(summary->planned_path_length_m, planned);
}

TEST_F(SessionStore, SummaryWithoutGroundTruthHasNoPathLength) {
  Session s = test::makeSession(48);
  s.ground_truth.clear();
  ASSERT_TRUE(writeSession(root_ / "nogt", s));
  auto summary = summarizeSession(root_ / "nogt");
  ASSERT_TRUE(summary) << summary.message();
  EXPECT_FALSE(summary->ground_truth_path_length_m.has_value());
  EXPECT_EQ(summary->num_ground_truth_poses, 0u);
}

TEST_F(SessionStore, SummaryNamesATruncatedScan) {
  const std::string full = readText(dir_ / "scans/001.pcd");
  writeText(dir_ / "scans/001.pcd", full.substr(0, full.size() - 1));
  auto summary = summarizeSession(dir_);
  ASSERT_FALSE(summary);
  EXPECT_HAS(summary.message(), (dir_ / "scans/001.pcd").string() + ": truncated: binary data needs");
}

TEST_F(SessionStore, SummaryNamesACorruptLogLine) {
  std::string imu = readText(dir_ / "imu.csv");
  const std::size_t line5 = [&] {
    std::size_t pos = 0;
    for (int i = 0; i < 4; ++i) pos = imu.find('\n', pos) + 1;
    return pos;
  }();
  imu.replace(line5, imu.find(',', line5) - line5, "oops");
  writeText(dir_ / "imu.csv", imu);
  auto summary = summarizeSession(dir_);
  ASSERT_FALSE(summary);
  EXPECT_EQ(summary.message(), (dir_ / "imu.csv").string() + ":5: column 't': expected a number, found 'oops'");
}

TEST(SessionManifestText, FormatThenParseGivesTheSameManifest) {
  SessionManifest m = test::makeSession(49).manifest;
  for (std::size_t i = 0; i < m.scans.size(); ++i) {
    m.scans[i].index = static_cast<int>(i);
    m.scans[i].file = "elsewhere/scan" + std::to_string(i) + ".pcd";
    m.scans[i].num_points = 1000 + i;
  }
  m.has_odometry = true;
  auto text = formatSessionManifest(m);
  ASSERT_TRUE(text) << text.message();
  auto back = parseSessionManifest(*text, "mem.json");
  ASSERT_TRUE(back) << back.message();
  expectSameManifest(*back, m);
}

TEST(SessionManifestText, FormatRefusesAnInvalidManifest) {
  SessionManifest m;
  m.robot.footprint_length_m = std::nan("");
  auto text = formatSessionManifest(m);
  ASSERT_FALSE(text);
  EXPECT_HAS(text.message(), "footprint_length_m");
}

TEST(SessionManifestText, TopLevelArrayIsRejected) {
  auto m = parseSessionManifest("[1, 2]\n", "x.json");
  ASSERT_FALSE(m);
  EXPECT_EQ(m.message(), "x.json:1: expected an object, found an array");
}

TEST(SessionManifestText, TrailingGarbageIsASyntaxError) {
  auto m = parseSessionManifest("{}\n}", "x.json");
  ASSERT_FALSE(m);
  EXPECT_HAS(m.message(), "x.json:2:1: syntax error while parsing value - unexpected '}'; expected end of input");
}

TEST(SessionManifestText, NumberOverflowIsAnError) {
  auto m = parseSessionManifest("{\"format\": 1e999}", "x.json");
  ASSERT_FALSE(m);
  EXPECT_HAS(m.message(), "x.json:1:");
  EXPECT_HAS(m.message(), "1e999");
}

}  // namespace
}  // namespace tilam

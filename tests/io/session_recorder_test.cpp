// The recorder of tilam-robot: what it leaves on disk, read back by the session reader, also after the process
// was killed at arbitrary moments.
#include "tilam/io/session_recorder.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "io_test_util.h"
#include "tilam/io/session_store.h"

namespace tilam {
namespace {

using test::freshDir;
using test::makeSession;

SessionManifest withoutScans(SessionManifest m) {
  m.scans.clear();
  return m;
}

// Records `s` as a robot would: samples in time order, each scan when its sweep ends.
void record(SessionRecorder& recorder, const Session& s) {
  std::size_t imu = 0, odo = 0, truth = 0, marker = 0;
  for (std::size_t i = 0; i <= s.scans.size(); ++i) {
    const double until = i < s.scans.size() ? s.manifest.scans[i].t_s + s.manifest.scans[i].duration_s : 1e300;
    for (; imu < s.imu.size() && s.imu[imu].t_s <= until; ++imu) ASSERT_TRUE(recorder.addImu(s.imu[imu]));
    for (; odo < s.odometry.size() && s.odometry[odo].t_s <= until; ++odo)
      ASSERT_TRUE(recorder.addOdometry(s.odometry[odo]));
    for (; truth < s.ground_truth.size() && s.ground_truth[truth].t_s <= until; ++truth)
      ASSERT_TRUE(recorder.addGroundTruth(s.ground_truth[truth]));
    for (; marker < s.markers.size() && s.markers[marker].t_s <= until; ++marker)
      ASSERT_TRUE(recorder.addMarker(s.markers[marker]));
    if (i < s.scans.size()) {
      const Status added = recorder.addScan(s.scans[i], s.manifest.scans[i].t_s, s.manifest.scans[i].duration_s);
      ASSERT_TRUE(added) << added.message();
    }
  }
}

TEST(SessionRecorder, ARecordedSessionReadsBackAsTheSessionItRecorded) {
  const Session s = makeSession(3);
  const std::filesystem::path dir = freshDir() / "rec";
  {
    Result<SessionRecorder> recorder = SessionRecorder::create(dir, withoutScans(s.manifest), {false, true, true});
    ASSERT_TRUE(recorder) << recorder.message();
    record(*recorder, s);
    ASSERT_TRUE(recorder->flush(true));
    EXPECT_EQ(recorder->numScans(), s.scans.size());
  }
  const Result<Session> back = readSession(dir);
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->scans.size(), s.scans.size());
  for (std::size_t i = 0; i < s.scans.size(); ++i) {
    test::expectSameScan(back->scans[i], s.scans[i]);
    EXPECT_EQ(back->manifest.scans[i].t_s, s.manifest.scans[i].t_s);
    EXPECT_EQ(back->manifest.scans[i].duration_s, s.manifest.scans[i].duration_s);
  }
  ASSERT_EQ(back->imu.size(), s.imu.size());
  for (std::size_t i = 0; i < s.imu.size(); ++i) EXPECT_EQ(back->imu[i].t_s, s.imu[i].t_s);
  EXPECT_EQ(back->odometry.size(), s.odometry.size());
  EXPECT_EQ(back->ground_truth.size(), s.ground_truth.size());
  EXPECT_EQ(back->markers.size(), s.markers.size());
  EXPECT_EQ(back->manifest.robot.T_B_L.matrix(), s.manifest.robot.T_B_L.matrix());
}

// The child records the session over and over into the same directory (each round a fresh recording) until it
// is killed; the parent kills it at a different moment each time and reads what is left.
TEST(SessionRecorder, AKilledRecorderLeavesAValidSessionUpToItsLastListedScan) {
  const Session s = makeSession(4);
  const std::filesystem::path dir = freshDir() / "rec";
  int rounds_with_scans = 0;
  for (int round = 0; round < 12; ++round) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (int k = 0; k < 10000; ++k) {  // bounded: the child stops by itself if nobody kills it
        Result<SessionRecorder> recorder = SessionRecorder::create(dir, withoutScans(s.manifest), {true, true, true});
        if (!recorder) {
          std::fprintf(stderr, "child: %s\n", recorder.message().c_str());
          _exit(3);
        }
        for (std::size_t i = 0; i < s.scans.size(); ++i) {
          for (const ImuSample& imu : s.imu)
            if (imu.t_s > (i == 0 ? -1.0 : s.manifest.scans[i - 1].t_s) && imu.t_s <= s.manifest.scans[i].t_s)
              (void)recorder->addImu(imu);
          if (!recorder->addScan(s.scans[i], s.manifest.scans[i].t_s, s.manifest.scans[i].duration_s)) _exit(4);
        }
      }
      _exit(0);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(2000 + 15000 * round));
    kill(child, SIGKILL);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    if (WIFEXITED(status)) {
      ASSERT_EQ(WEXITSTATUS(status), 0) << "the child failed to record";
    }
    // At most the sibling the killed child was making is left beside it; the next recording removes it.
    int siblings = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir.parent_path()))
      siblings += entry.path().filename() != "rec";
    EXPECT_LE(siblings, 1) << "round " << round;
    if (!std::filesystem::exists(dir / "session.json")) continue;  // killed before the first manifest
    const Result<Session> back = readSession(dir);
    ASSERT_TRUE(back) << "round " << round << ": " << back.message();
    for (std::size_t i = 0; i < back->scans.size(); ++i) test::expectSameScan(back->scans[i], s.scans[i]);
    if (!back->scans.empty()) ++rounds_with_scans;
  }
  EXPECT_GT(rounds_with_scans, 0);
}

TEST(SessionRecorder, AnExistingDirectoryIsKeptUnlessItIsASessionAndOverwriteIsAsked) {
  const std::filesystem::path root = freshDir();
  const Session s = makeSession(5);
  std::filesystem::create_directories(root / "other");
  test::writeText(root / "other" / "notes.txt", "keep me");
  const Result<SessionRecorder> refused = SessionRecorder::create(root / "other", withoutScans(s.manifest));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("exists"), std::string::npos) << refused.message();
  const Result<SessionRecorder> not_session =
      SessionRecorder::create(root / "other", withoutScans(s.manifest), {true, false, false});
  ASSERT_FALSE(not_session);
  EXPECT_NE(not_session.message().find("not a session"), std::string::npos) << not_session.message();
  EXPECT_EQ(test::readText(root / "other" / "notes.txt"), "keep me");

  ASSERT_TRUE(writeSession(root / "old", s));
  EXPECT_FALSE(SessionRecorder::create(root / "old", withoutScans(s.manifest)));
  Result<SessionRecorder> replaced =
      SessionRecorder::create(root / "old", withoutScans(s.manifest), {true, false, false});
  ASSERT_TRUE(replaced) << replaced.message();
  const Result<Session> fresh = readSession(root / "old");
  ASSERT_TRUE(fresh) << fresh.message();
  EXPECT_TRUE(fresh->scans.empty());
}

TEST(SessionRecorder, OutOfOrderInputIsAnErrorNamingTheFile) {
  const Session s = makeSession(6);
  const std::filesystem::path dir = freshDir() / "rec";
  Result<SessionRecorder> recorder = SessionRecorder::create(dir, withoutScans(s.manifest));
  ASSERT_TRUE(recorder);
  ASSERT_TRUE(recorder->addImu(s.imu[1]));
  const Status earlier = recorder->addImu(s.imu[0]);
  ASSERT_FALSE(earlier);
  EXPECT_NE(earlier.message().find("imu.csv"), std::string::npos) << earlier.message();
  ASSERT_TRUE(recorder->addScan(s.scans[0], 10.0, 5.0));
  const Status overlapping = recorder->addScan(s.scans[1], 12.0, 5.0);
  ASSERT_FALSE(overlapping);
  EXPECT_NE(overlapping.message().find("scans/001.pcd"), std::string::npos) << overlapping.message();
  EXPECT_EQ(recorder->numScans(), 1u);
  const Result<Session> back = readSession(dir);
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(back->scans.size(), 1u);
}

}  // namespace
}  // namespace tilam

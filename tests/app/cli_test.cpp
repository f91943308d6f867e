// The tilam command line, run as a subprocess: exit codes, messages, determinism, bad sessions.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "command_run.h"
#include "real_data.h"
#include "tilam/core/format.h"
#include "tilam/core/ground/ground_filter.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/tum.h"

namespace {

namespace fs = std::filesystem;

using tilam::test::caseDir;
using tilam::test::CommandRun;
using tilam::test::quoted;
using tilam::test::scratch;
using tilam::test::slurp;

// Runs `tilam ARGS`.
CommandRun tilam(const std::string& args) { return tilam::test::runCommand(TILAM_CLI, args); }

// Every regular file below `dir`, relative path -> bytes.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = slurp(e.path());
  }
  return files;
}

void truncateFile(const fs::path& p, double keep_fraction) {
  const auto size = fs::file_size(p);
  fs::resize_file(p, static_cast<std::uintmax_t>(static_cast<double>(size) * keep_fraction));
}

class SimulatedSession : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch("paper-seed3") / "session";
    const CommandRun r = tilam("simulate --scenario paper --seed 3 --out '" + dir_.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // A fresh copy of the simulated session, to damage.
  fs::path copy(const std::string& name) const {
    const fs::path target = scratch(name) / "session";
    fs::copy(dir_, target, fs::copy_options::recursive);
    return target;
  }
  fs::path dir_;
};

TEST(Cli, HelpAndVersionExitZero) {
  CommandRun help = tilam("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("simulate"), std::string::npos);
  EXPECT_NE(help.out.find("info"), std::string::npos);
  CommandRun version = tilam("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("tilam "), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(tilam("").exit_code, 2);
  EXPECT_EQ(tilam("frobnicate").exit_code, 2);
  EXPECT_EQ(tilam("simulate --seed 1").exit_code, 2);  // --out missing
  EXPECT_EQ(tilam("simulate --out x --seed minus-one").exit_code, 2);
}

TEST(Cli, UnknownScenarioFailsWithTheValidNames) {
  const fs::path dir = scratch("unknown-scenario");
  CommandRun r = tilam("simulate --scenario moon --out '" + (dir / "s").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("moon"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("paper"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "s"));
}

TEST(Cli, BenchSimulateWritesJsonWithBothThreadCounts) {
  const fs::path json = scratch("bench") / "simulate.json";
  CommandRun r = tilam("bench simulate --repeats 1 --json '" + json.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = slurp(json);
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << json << " is not JSON:\n" << text;
  ASSERT_TRUE(doc.is_object()) << text;
  EXPECT_EQ(doc.value("bench", ""), "simulate");
  EXPECT_EQ(doc.value("scenario", ""), "paper");
  EXPECT_EQ(doc.value("seed", -1), 1);
  ASSERT_TRUE(doc.contains("hardware_concurrency") && doc["hardware_concurrency"].is_number_integer()) << text;
  const int all = doc["hardware_concurrency"].get<int>();
  ASSERT_GE(all, 1);
  ASSERT_TRUE(doc.contains("cases") && doc["cases"].is_array()) << text;
  // The paper scenario's LMS200: 361 turntable lines (0.5 deg over 180 deg) x 161 beams (-50..30 deg at 0.5 deg),
  // and at the 0.25 deg fan 321 beams; each on all threads and on one.
  const std::map<std::string, long> rays = {{"scenario", 361L * 161}, {"beam_step_0.25deg", 361L * 321}};
  std::map<std::pair<std::string, int>, long> returns;
  for (const nlohmann::json& c : doc["cases"]) {
    ASSERT_TRUE(c.is_object()) << c.dump();
    EXPECT_EQ(c.value("name", ""), "simulate_scan") << c.dump();
    const std::string laser = c.value("laser", "");
    ASSERT_EQ(rays.count(laser), 1u) << c.dump();
    const int threads = c.value("threads", -1);
    EXPECT_TRUE(threads == all || threads == 1) << c.dump();
    EXPECT_EQ(c.value("rays", -1L), rays.at(laser)) << c.dump();
    EXPECT_EQ(c.value("repeats", -1), 1) << c.dump();
    const long n = c.value("returns", -1L);
    EXPECT_GT(n, rays.at(laser) / 2) << "most rays hit the terrain: " << c.dump();
    EXPECT_LE(n, rays.at(laser)) << c.dump();
    const double median = c.value("median_s", -1.0), lo = c.value("min_s", -1.0), hi = c.value("max_s", -1.0);
    EXPECT_GT(lo, 0.0) << c.dump();
    EXPECT_LE(lo, median) << c.dump();
    EXPECT_LE(median, hi) << c.dump();
    EXPECT_NEAR(c.value("rays_per_s", -1.0), static_cast<double>(rays.at(laser)) / median,
                1e-9 * static_cast<double>(rays.at(laser)) / median)
        << c.dump();
    returns[{laser, threads}] = n;
  }
  EXPECT_EQ(doc["cases"].size(), 4u) << text;
  // Both thread counts per laser, and the same returns on each (the ray caster is deterministic).
  for (const auto& [laser, count] : rays) {
    ASSERT_EQ(returns.count({laser, all}), 1u) << laser << " on " << all << " threads: " << text;
    ASSERT_EQ(returns.count({laser, 1}), 1u) << laser << " on 1 thread: " << text;
    EXPECT_EQ(returns.at({laser, all}), returns.at({laser, 1})) << laser;
  }
  EXPECT_NE(r.out.find("rays/s"), std::string::npos) << r.out;
}

const fs::path kData = tilam::test::realDataDir();

// Rotation angle (deg) and translation (m) between two 4x4 row-major matrices given as 16 numbers each.
std::pair<double, double> poseDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double trace = 0.0, dt2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) trace += a[4 * k + i] * b[4 * k + i];  // trace(A^T B)
    dt2 += (a[4 * i + 3] - b[4 * i + 3]) * (a[4 * i + 3] - b[4 * i + 3]);
  }
  const double c = std::max(-1.0, std::min(1.0, (trace - 1.0) / 2.0));
  return {std::acos(c) * 180.0 / M_PI, std::sqrt(dt2)};
}

std::vector<double> numbers(const std::string& text) {
  std::vector<double> v;
  std::istringstream in(text);
  for (double x; in >> x;) v.push_back(x);
  return v;
}

TEST(CliMerge, CarPairMatchesTheListedTransformWithinThreeCentimetres) {
  TILAM_REQUIRE_REAL_DATA("libpointmatcher-car-pair");
  const fs::path out = scratch("car") / "T.txt";
  const fs::path aligned = scratch("car") / "aligned.ply";
  CommandRun r = tilam("merge '" + (kData / "libpointmatcher-car-pair" / "car_cloud401.csv").string() + "' '" +
                       (kData / "libpointmatcher-car-pair" / "car_cloud400.csv").string() + "' --out '" + out.string() +
                       "' --aligned '" + aligned.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  // gT of car_cloud401 in carCloudList.csv (maps 401 into 400).
  const std::vector<double> gT = {0.981715, 0.169605, -0.0864239, 0.0614127,  -0.152902, 0.973034, 0.172703, 0.191433,
                                  0.113385, -0.15633, 0.981175,   -0.0338571, 0,         0,        0,        1};
  const std::vector<double> T = numbers(slurp(out));
  ASSERT_EQ(T.size(), 16u) << slurp(out);
  const auto [deg, m] = poseDifference(T, gT);
  EXPECT_LT(m, 0.03) << slurp(out);
  EXPECT_LT(deg, 0.3) << slurp(out);
  EXPECT_TRUE(fs::exists(aligned));
  EXPECT_NE(r.out.find("accepted"), std::string::npos) << r.out;
}

TEST(CliMerge, Koide3PairMatchesTheReferenceWithinThreeCentimetres) {
  TILAM_REQUIRE_REAL_DATA("koide3-gicp-pair");
  const fs::path dir = kData / "koide3-gicp-pair";
  CommandRun r =
      tilam("merge '" + (dir / "251371071.pcd").string() + "' '" + (dir / "251370668.pcd").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json result = nlohmann::json::parse(r.out);
  std::vector<double> T;
  for (const auto& row : result.at("T_target_source")) {
    for (const auto& v : row) T.push_back(v.get<double>());
  }
  ASSERT_EQ(T.size(), 16u) << r.out;
  const std::vector<double> reference = numbers(slurp(dir / "small_gicp_T_target_source.txt"));
  const auto [deg, m] = poseDifference(T, reference);
  EXPECT_LT(m, 0.03);
  EXPECT_LT(deg, 0.3);
  EXPECT_TRUE(result.at("converged").get<bool>());
  EXPECT_TRUE(result.at("accepted").get<bool>());
  EXPECT_GT(result.at("inlier_ratio").get<double>(), 0.9);
}

TEST(CliMerge, ThreadCountDoesNotChangeTheTransform) {
  TILAM_REQUIRE_REAL_DATA("koide3-gicp-pair");
  const fs::path dir = kData / "koide3-gicp-pair";
  const std::string pair = "'" + (dir / "251371071.pcd").string() + "' '" + (dir / "251370668.pcd").string() + "'";
  const fs::path one = scratch("threads") / "one.txt", all = scratch("threads") / "all.txt";
  ASSERT_EQ(tilam("merge " + pair + " --threads 1 --out '" + one.string() + "'").exit_code, 0);
  ASSERT_EQ(tilam("merge " + pair + " --threads 0 --out '" + all.string() + "'").exit_code, 0);
  EXPECT_EQ(slurp(one), slurp(all));
}

TEST(CliBench, RegistrationBenchRunsOursAndThePeersOnTheSimulatedPair) {
  const fs::path json = scratch("bench") / "registration.json";
  CommandRun r = tilam("bench registration --data '" + kData.string() +
                       "' --cases sim-paper --methods tilam-gicp,pcl-gicp-voxel,open3d-gicp-voxel --repeats 1 "
                       "--no-scaling --json '" +
                       json.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json doc = nlohmann::json::parse(slurp(json));
  ASSERT_EQ(doc.at("cases").size(), 1u);
  const auto& methods = doc.at("cases").at(0).at("methods");
  ASSERT_GE(methods.size(), 2u);  // open3d only where python3-open3d is installed
  for (const auto& m : methods) {
    ASSERT_FALSE(m.contains("error")) << m.dump();
    EXPECT_GT(m.at("median_s").get<double>(), 0.0) << m.dump();
  }
  const auto& ours = methods.at(0);
  EXPECT_EQ(ours.at("method"), "tilam-gicp");
  EXPECT_TRUE(ours.at("accurate").get<bool>()) << ours.dump();
  EXPECT_TRUE(ours.at("accepted").get<bool>()) << ours.dump();
}

TEST(CliBench, UnknownCaseOrMethodFailsWithTheValidNames) {
  CommandRun c = tilam("bench registration --data '" + kData.string() + "' --cases moon --no-scaling");
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_NE(c.err.find("koide3"), std::string::npos) << c.err;
  CommandRun m = tilam("bench registration --data '" + kData.string() + "' --methods ndt --no-scaling");
  EXPECT_EQ(m.exit_code, 1);
  EXPECT_NE(m.err.find("tilam-gicp"), std::string::npos) << m.err;
}

TEST(CliMerge, NoOverlapIsRejectedWithExitOneAndNothingWritten) {
  TILAM_REQUIRE_REAL_DATA("libpointmatcher-car-pair");
  const fs::path dir = kData / "libpointmatcher-car-pair";
  const fs::path out = scratch("far") / "T.txt";
  CommandRun r = tilam("merge '" + (dir / "car_cloud401.csv").string() + "' '" + (dir / "car_cloud400.csv").string() +
                       "' --init-pose 500 0 0 0 0 0 --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("reject"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

// A small cloud of our own for the tests of bad arguments, which need a readable file but no real data.
fs::path syntheticCloud(const std::string& name) {
  const fs::path file = scratch(name) / "cloud.xyz";
  std::ofstream xyz(file);
  for (int i = 0; i < 200; ++i) xyz << 0.1 * i << " " << std::sin(0.3 * i) << " " << 0.01 * i << "\n";
  return file;
}

TEST(CliMerge, BadInputsNameTheFileOrOption) {
  const fs::path car = syntheticCloud("merge-bad");
  CommandRun missing = tilam("merge /nonexistent/a.pcd '" + car.string() + "'");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/a.pcd"), std::string::npos) << missing.err;
  CommandRun method = tilam("merge '" + car.string() + "' '" + car.string() + "' --method ndt");
  EXPECT_EQ(method.exit_code, 1);
  EXPECT_NE(method.err.find("--method"), std::string::npos) << method.err;
  EXPECT_EQ(tilam("merge '" + car.string() + "' '" + car.string() + "' --init T.txt --init-pose 0 0 0 0 0 0").exit_code,
            2);
  EXPECT_EQ(tilam("merge '" + car.string() + "' '" + car.string() + "' --init-pose 1 2 3").exit_code, 2);
  EXPECT_EQ(tilam("merge '" + car.string() + "'").exit_code, 2);
}

const fs::path kKittiFrame = kData / "kitti00-semantickitti-6frames" / "000000.bin";

tilam::PointCloud readCloud(const fs::path& path) {
  tilam::Result<tilam::LoadedCloud> loaded = tilam::readPointCloud(path);
  EXPECT_TRUE(loaded.isOk()) << loaded.message();
  return loaded.isOk() ? loaded->cloud : tilam::PointCloud{};
}

TEST(CliGround, KittiBinGetsAGroundFieldWithTheInputPointsInOrder) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const fs::path out = scratch("ground") / "000000.pcd";
  CommandRun r = tilam("ground '" + kKittiFrame.string() + "' --sensor-height 1.73 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("124668 points"), std::string::npos) << r.out;
  const std::string text = slurp(out);
  EXPECT_NE(text.find("FIELDS x y z intensity ground\n"), std::string::npos);
  EXPECT_NE(text.find("TYPE F F F F U\n"), std::string::npos);  // an integer field

  const tilam::PointCloud input = readCloud(kKittiFrame), written = readCloud(out);
  ASSERT_EQ(written.size(), input.size());
  EXPECT_EQ(written.points, input.points);  // float32 both: exact, in input order
  EXPECT_EQ(written.intensity, input.intensity);
  // The labels are the library's for the same cloud and sensor height.
  tilam::Result<std::vector<tilam::PointLabel>> expected = tilam::classifyGroundInSensorFrame(input, 1.73);
  ASSERT_TRUE(expected.isOk()) << expected.message();
  EXPECT_EQ(written.label, *expected);

  // Without --sensor-height the height is estimated from the data (KITTI: 1.73 m).
  const fs::path estimated = out.parent_path() / "estimated.pcd";
  CommandRun e = tilam("ground '" + kKittiFrame.string() + "' --out '" + estimated.string() + "'");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("estimated"), std::string::npos) << e.out;
  // An existing output is kept without --force.
  CommandRun again = tilam("ground '" + kKittiFrame.string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find(out.string()), std::string::npos) << again.err;
}

TEST(CliGround, BadInputFailsNamingTheFile) {
  const fs::path dir = scratch("ground-bad");
  CommandRun missing = tilam("ground /nonexistent/scan.bin --out '" + (dir / "o.pcd").string() + "'");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/scan.bin"), std::string::npos) << missing.err;
  const fs::path partial = dir / "partial.bin";
  std::ofstream(partial, std::ios::binary) << std::string(24, '\0');  // one and a half KITTI records
  CommandRun truncated = tilam("ground '" + partial.string() + "' --out '" + (dir / "o.pcd").string() + "'");
  EXPECT_EQ(truncated.exit_code, 1);
  EXPECT_NE(truncated.err.find(partial.string()), std::string::npos) << truncated.err;
  EXPECT_FALSE(fs::exists(dir / "o.pcd"));
}

TEST(CliGround, MissingOrWrongArgumentsExitTwo) {
  const std::string frame = "'" + syntheticCloud("ground-args").string() + "'";
  EXPECT_EQ(tilam("ground").exit_code, 2);
  EXPECT_EQ(tilam("ground " + frame).exit_code, 2);                   // --out missing
  EXPECT_EQ(tilam("ground --out x.pcd").exit_code, 2);                // INPUT missing
  EXPECT_EQ(tilam("ground " + frame + " --out x.ply").exit_code, 2);  // the ground field is PCD only
  EXPECT_EQ(tilam("ground " + frame + " --out x.pcd --sensor-height -1").exit_code, 2);
}

// The first 500 points of KITTI frame 000000 with point 105's z set to -8.3e32 (found by mutating real files):
// `tilam ground` died of a segmentation fault in estimateSensorHeight. Now every method takes it, and the
// absurd point is non-ground.
TEST(CliGround, RegressionAbsurdDepthInAKittiPrefixIsNonGroundNotACrash) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const fs::path dir = scratch("ground-absurd");
  std::string bytes = slurp(kKittiFrame).substr(0, 500 * 16);
  ASSERT_EQ(bytes.size(), 500u * 16u);
  const float z = -8.3e32f;
  std::memcpy(&bytes[105 * 16 + 8], &z, sizeof z);
  const fs::path mutated = dir / "000000-first500-z105.bin";
  std::ofstream(mutated, std::ios::binary) << bytes;
  // The prefix is KITTI's top ring, all above the sensor: the absurd depth was the only point below it. Without
  // a height: a clear error naming the file.
  CommandRun estimate = tilam("ground '" + mutated.string() + "' --out '" + (dir / "o.pcd").string() + "'");
  EXPECT_EQ(estimate.exit_code, 1) << estimate.err;
  EXPECT_NE(estimate.err.find(mutated.string()), std::string::npos) << estimate.err;
  EXPECT_NE(estimate.err.find("give the height"), std::string::npos) << estimate.err;
  for (const char* method : {"auto", "scan", "map"}) {
    const fs::path out = dir / (std::string(method) + ".pcd");
    CommandRun r = tilam("ground '" + mutated.string() + "' --sensor-height 1.73 --method " + method + " --out '" +
                         out.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    const tilam::PointCloud written = readCloud(out);
    ASSERT_EQ(written.size(), 500u) << method;
    EXPECT_EQ(written.label[105], tilam::PointLabel::NonGround) << method;
    const std::string says = method == std::string("auto") ? "detected" : std::string(method) + " method";
    EXPECT_NE(r.out.find(says), std::string::npos) << r.out;
  }
}

// The synthetic wavy map of `tilam bench ground` at 200,000 points (same extent, a fiftieth of the density): `auto`
// detects a map and the map method keeps it all ground; `--method scan` says so and does not.
TEST(CliGround, MethodAutoSplitsASyntheticMapWithTheMapMethod) {
  const fs::path dir = scratch("ground-map");
  std::ofstream xyz(dir / "map.xyz");
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int i = 0; i < 200000; ++i) {
    const double x = u(rng), y = u(rng);
    xyz << x << " " << y << " " << 0.05 * x + 0.3 * std::sin(y / 7.0) << "\n";
  }
  xyz.close();
  CommandRun r = tilam("ground '" + (dir / "map.xyz").string() + "' --out '" + (dir / "auto.pcd").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("map method"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("detected"), std::string::npos) << r.out;
  const tilam::PointCloud written = readCloud(dir / "auto.pcd");
  ASSERT_EQ(written.size(), 200000u);
  EXPECT_EQ(std::count(written.label.begin(), written.label.end(), tilam::PointLabel::Ground), 200000);
  CommandRun scan =
      tilam("ground '" + (dir / "map.xyz").string() + "' --method scan --out '" + (dir / "scan.pcd").string() + "'");
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  EXPECT_NE(scan.out.find("scan method"), std::string::npos) << scan.out;
  EXPECT_NE(scan.out.find("chosen"), std::string::npos) << scan.out;
  EXPECT_EQ(tilam("ground '" + (dir / "map.xyz").string() + "' --method csf --out x.pcd").exit_code, 2);
}

TEST(CliGround, MethodAutoKeepsAKittiScanAScan) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const fs::path dir = scratch("ground-kitti-auto");
  CommandRun kitti = tilam("ground '" + kKittiFrame.string() + "' --out '" + (dir / "kitti.pcd").string() + "'");
  ASSERT_EQ(kitti.exit_code, 0) << kitti.err;
  EXPECT_NE(kitti.out.find("scan method"), std::string::npos) << kitti.out;
  EXPECT_NE(kitti.out.find("detected"), std::string::npos) << kitti.out;
}

TEST(CliBench, GroundBenchWritesJsonWithTimingsAndScores) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const fs::path json = scratch("bench") / "ground.json";
  CommandRun r = tilam("bench ground --data " + tilam::test::quoted(kData) +
                       " --repeats 1 --map-repeats 1 --map-points 100000 --json '" + json.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json doc = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(doc.at("bench"), "ground");
  EXPECT_EQ(doc.at("threads"), 1);
  // KITTI 000000, a simulated scan, the merged map of its session, the synthetic map.
  ASSERT_EQ(doc.at("cases").size(), 4u);
  EXPECT_EQ(doc.at("cases").at(0).at("points"), 124668);
  EXPECT_EQ(doc.at("cases").at(3).at("name"), "synthetic_map_100000");
  for (const auto& c : doc.at("cases")) {
    const bool map = c.at("kind") == "map";
    EXPECT_EQ(c.at("detected").at("kind"), c.at("kind")) << c.dump();
    EXPECT_GT(c.at("detected").at("median_s").get<double>(), 0.0) << c.dump();
    const auto& scan = c.at("methods").at(0);
    const auto& ours = c.at("methods").at(map ? 1 : 0);  // the method the detector picks
    EXPECT_EQ(scan.at("method"), "tilam-ground");
    EXPECT_EQ(c.at("methods").at(1).at("method"), "tilam-ground-map");
    EXPECT_GT(ours.at("median_s").get<double>(), 0.0) << ours.dump();
    EXPECT_GT(ours.at("points_per_s").get<double>(), 0.0) << ours.dump();
    EXPECT_GE(ours.at("precision").get<double>(), 0.95) << ours.dump();
    EXPECT_GE(ours.at("recall").get<double>(), 0.95) << ours.dump();
    if (!map) {
      EXPECT_EQ(c.at("methods").at(2).at("method"), "height-threshold");
    }
  }
}

TEST(Cli, InfoOnMissingDirectoryNamesIt) {
  CommandRun r = tilam("info /nonexistent/tilam-session");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/tilam-session"), std::string::npos) << r.err;
}

TEST_F(SimulatedSession, SameSeedGivesIdenticalBytes) {
  const fs::path again = scratch("paper-seed3-again") / "session";
  CommandRun r = tilam("simulate --scenario paper --seed 3 --out '" + again.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto a = tree(dir_), b = tree(again);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs";
  }
}

TEST_F(SimulatedSession, OtherSeedGivesOtherScans) {
  const fs::path other = scratch("paper-seed4") / "session";
  ASSERT_EQ(tilam("simulate --scenario paper --seed 4 --out '" + other.string() + "'").exit_code, 0);
  EXPECT_NE(slurp(dir_ / "scans" / "000.pcd"), slurp(other / "scans" / "000.pcd"));
}

TEST_F(SimulatedSession, ExistingOutputIsKeptWithoutForce) {
  const std::string before = slurp(dir_ / "session.json");
  CommandRun r = tilam("simulate --scenario paper --seed 9 --out '" + dir_.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(dir_.string()), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ / "session.json"), before);
}

TEST_F(SimulatedSession, InfoDescribesTheSession) {
  CommandRun r = tilam("info '" + dir_.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* word : {"scans", "points", "duration", "path length", "imu.csv", "odom.csv", "ground_truth.csv"}) {
    EXPECT_NE(r.out.find(word), std::string::npos) << "missing '" << word << "' in:\n" << r.out;
  }
}

TEST_F(SimulatedSession, InfoOnTruncatedManifestFailsNamingIt) {
  const fs::path s = copy("truncated-manifest");
  truncateFile(s / "session.json", 0.5);
  CommandRun r = tilam("info '" + s.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("session.json"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << "partial output: " << r.out;
}

TEST_F(SimulatedSession, InfoOnTruncatedScanFailsNamingIt) {
  const fs::path s = copy("truncated-scan");
  truncateFile(s / "scans" / "001.pcd", 0.7);
  CommandRun r = tilam("info '" + s.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("001.pcd"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << "partial output: " << r.out;
}

TEST_F(SimulatedSession, InfoOnCorruptCsvRowNamesFileAndLine) {
  const fs::path s = copy("corrupt-imu");
  std::string imu = slurp(s / "imu.csv");
  const auto third_line = imu.find('\n', imu.find('\n', imu.find('\n') + 1) + 1) + 1;
  imu.insert(third_line, "12.5,nan,0,0,0,0,0\n");
  std::ofstream(s / "imu.csv", std::ios::binary) << imu;
  CommandRun r = tilam("info '" + s.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("imu.csv:4"), std::string::npos) << r.err;
}

TEST_F(SimulatedSession, GroundAtTheTruePoseIsScoredAgainstTheTrueLabels) {
  const fs::path out = scratch("ground-session") / "scan1.pcd";
  CommandRun r = tilam("ground --session '" + dir_.string() + "' --scan 1 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ground-truth pose"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("precision"), std::string::npos) << r.out;
  const tilam::PointCloud scan = readCloud(dir_ / "scans" / "001.pcd"), written = readCloud(out);
  EXPECT_EQ(written.points, scan.points);  // the laser-frame points, in scan order
  ASSERT_EQ(written.label.size(), scan.size());
  EXPECT_GT(std::count(written.label.begin(), written.label.end(), tilam::PointLabel::Ground), 0);
  CommandRun bad = tilam("ground --session '" + dir_.string() + "' --scan 99 --out '" + out.string() + "' --force");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find(dir_.string()), std::string::npos) << bad.err;
}

TEST_F(SimulatedSession, ProcessWritesTrajectoryMapTerrainModelsAndReport) {
  const fs::path s = copy("process");
  CommandRun r = tilam("process '" + s.string() + "' --no-convergence");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path results = s / "results" / "tilam";
  EXPECT_NE(r.out.find(results.string()), std::string::npos) << r.out;
  const nlohmann::json report = nlohmann::json::parse(slurp(results / "report.json"));
  EXPECT_EQ(report["format"], "tilam-report");
  EXPECT_EQ(report["method"], "tilam");
  EXPECT_EQ(report["scans"]["in_session"], 6);
  EXPECT_EQ(report["scans"]["used"], 3);  // 0, 6 and 12 m
  EXPECT_EQ(report["icp_matches"], 2);    // the paper's two matches for the 15 m path
  EXPECT_EQ(report["table1_marker_errors"]["scored"], 12);
  EXPECT_TRUE(report["table3_convergence"].empty());
  EXPECT_NE(slurp(results / "report.md").find("Table 1"), std::string::npos);
  // report.md's observability table: a row per interval, its numbers report.json's.
  const std::string md = slurp(results / "report.md");
  ASSERT_NE(md.find("## Observability"), std::string::npos) << md;
  ASSERT_GE(report["observability"]["intervals"].size(), 2U);  // from the scans at 0 and 6 m at least
  for (const nlohmann::json& i : report["observability"]["intervals"]) {
    const std::string row =
        "| " + std::to_string(i["interval"].get<int>()) + " | " + tilam::formatFixed(i["t0_s"].get<double>(), 1) + "–" +
        tilam::formatFixed(i["t1_s"].get<double>(), 1) + " | " + tilam::formatFixed(i["distance_m"].get<double>(), 2) +
        " | " + std::to_string(i["constraints"].get<int>()) + " | " +
        (i["terrain_along_sigma_m"].is_null() ? std::string("∞")
                                              : tilam::formatFixed(i["terrain_along_sigma_m"].get<double>(), 3)) +
        " | " + tilam::formatFixed(i["odometry_drift_sigma_m"].get<double>(), 3) + " | ";
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
  }
  // One TUM line per IMU sample, on the session clock.
  const std::string tum = slurp(results / "trajectory.tum");
  const auto lines = std::count(tum.begin(), tum.end(), '\n');
  const std::string imu = slurp(s / "imu.csv");
  EXPECT_EQ(lines - 1, std::count(imu.begin(), imu.end(), '\n') - 1);  // both have one header line
  const tilam::PointCloud map = readCloud(results / "map.pcd");
  EXPECT_GT(map.size(), 10000u);
  EXPECT_EQ(map.label.size(), map.size());
  EXPECT_NE(slurp(results / "map.pcd").find("ground"), std::string::npos);
  for (const char* scan : {"000", "002", "004"}) {
    EXPECT_TRUE(fs::exists(results / "terrain" / (std::string(scan) + ".json"))) << scan;
    EXPECT_TRUE(fs::exists(results / "terrain" / (std::string(scan) + ".png"))) << scan;
  }
  // A second run replaces the directory whole and leaves no temp directory behind.
  ASSERT_EQ(tilam("process '" + s.string() + "' --no-convergence").exit_code, 0);
  for (const auto& e : fs::directory_iterator(s / "results"))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST_F(SimulatedSession, BaselinesAndAblationsGetTheirOwnResults) {
  const fs::path s = copy("baselines");
  ASSERT_EQ(tilam("process '" + s.string() + "' --method icp-slam").exit_code, 0);
  const nlohmann::json icp = nlohmann::json::parse(slurp(s / "results" / "icp-slam" / "report.json"));
  EXPECT_EQ(icp["scans"]["used"], 6);
  EXPECT_EQ(icp["icp_matches"], 5);
  ASSERT_EQ(tilam("process '" + s.string() + "' --method odometry").exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(s / "results" / "odometry" / "report.json"))["icp_matches"], 0);
  ASSERT_EQ(tilam("process '" + s.string() + "' --no-terrain-update").exit_code, 0);
  EXPECT_TRUE(fs::exists(s / "results" / "tilam-no-terrain-update" / "report.json"));
  // An estimator upgrade applies to any method and names its run.
  ASSERT_EQ(tilam("process '" + s.string() + "' --method icp-slam --estimate-scale").exit_code, 0);
  const nlohmann::json scaled = nlohmann::json::parse(slurp(s / "results" / "icp-slam-scale" / "report.json"));
  EXPECT_EQ(scaled["settings"]["estimate_odometry_scale"], true);
  EXPECT_EQ(icp["settings"]["estimate_odometry_scale"], false);
  ASSERT_EQ(tilam("process '" + s.string() + "' --estimate-tilt").exit_code, 0);
  const nlohmann::json tilted = nlohmann::json::parse(slurp(s / "results" / "tilam-tilt" / "report.json"));
  EXPECT_EQ(tilted["settings"]["estimate_model_tilt"], true);
  EXPECT_EQ(icp["settings"]["estimate_model_tilt"], false);
  // A smoothed run keeps the filter's own trajectory beside the smoothed one.
  ASSERT_EQ(tilam("process '" + s.string() + "' --method icp-slam --smooth").exit_code, 0);
  const fs::path smoothed = s / "results" / "icp-slam-smooth";
  EXPECT_EQ(nlohmann::json::parse(slurp(smoothed / "report.json"))["settings"]["smooth"], true);
  EXPECT_TRUE(fs::exists(smoothed / "trajectory.tum"));
  EXPECT_TRUE(fs::exists(smoothed / "filter_trajectory.tum"));
  EXPECT_FALSE(fs::exists(s / "results" / "icp-slam" / "filter_trajectory.tum"));
  CommandRun init = tilam("process '" + s.string() + "' --init-error 0.1,0.1,0.1 --terrain paper --json");
  ASSERT_EQ(init.exit_code, 0) << init.err;
  const nlohmann::json j = nlohmann::json::parse(init.out);
  EXPECT_EQ(j["variant"], "tilam-paper-terrain-init-0.1-0.1-0.1");
  EXPECT_EQ(j["settings"]["terrain_model"], "paper");
  EXPECT_FALSE(j.contains("initial_search"));
  EXPECT_EQ(j["settings"]["init_search_radius_m"], 0.0);
  // The initial-position search names its run, prints its outcome and records it in report.json.
  CommandRun search = tilam("process '" + s.string() + "' --init-error 1,1,1 --init-search 2 --no-convergence");
  ASSERT_EQ(search.exit_code, 0) << search.err;
  EXPECT_NE(search.out.find("initial search: "), std::string::npos) << search.out;
  EXPECT_NE(search.out.find(" hypotheses, "), std::string::npos) << search.out;
  const nlohmann::json sj = nlohmann::json::parse(slurp(s / "results" / "tilam-init-1-1-1-search-2" / "report.json"));
  EXPECT_EQ(sj["settings"]["init_search_radius_m"], 2.0);
  ASSERT_TRUE(sj.contains("initial_search"));
  EXPECT_EQ(sj["initial_search"]["accepted"], sj["initial_search"]["status"] == "accepted");
  EXPECT_GT(sj["initial_search"]["hypotheses"].get<int>(), 1000);  // pi * 20^2 cells of 0.1 m
  EXPECT_GE(sj["initial_search"]["search_s"].get<double>(), 0.0);
}

TEST_F(SimulatedSession, CompareRunsTheMethodsSideBySideWithTableThree) {
  const fs::path s = copy("compare");
  const fs::path md = scratch("compare-out") / "compare.md";
  CommandRun r =
      tilam("compare '" + s.string() + "' --no-ablations --convergence-errors 0.2 --markdown '" + md.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* method : {"| tilam |", "| icp-slam |", "| odometry |", "Table 3"})
    EXPECT_NE(r.out.find(method), std::string::npos) << method << "\n" << r.out;
  // The paper's Table 3 row only stands under the paper's columns (0.1 to 0.4 m), not under 0.2 m alone.
  EXPECT_EQ(r.out.find("| paper |"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(md), r.out);
  const nlohmann::json report = nlohmann::json::parse(slurp(s / "results" / "tilam" / "report.json"));
  ASSERT_EQ(report["table3_convergence"].size(), 1u);
  EXPECT_DOUBLE_EQ(report["table3_convergence"][0]["initial_error_m"][0].get<double>(), 0.2);
}

// The cells of a Markdown table row, trimmed; an escaped '|' stays in its cell.
std::vector<std::string> markdownCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += "\\|";
      ++i;
    } else if (line[i] == '|') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  for (std::string& c : cells) {
    c.erase(0, c.find_first_not_of(' '));
    c.erase(c.find_last_not_of(' ') + 1);
  }
  if (!cells.empty()) cells.erase(cells.begin());  // before the first '|'
  return cells;
}

// The cells of the first row of `md` whose first cells are `first`, or nothing.
std::vector<std::string> markdownRow(const std::string& md, const std::vector<std::string>& first) {
  std::istringstream lines(md);
  for (std::string line; std::getline(lines, line);) {
    const std::vector<std::string> cells = markdownCells(line);
    if (cells.size() >= first.size() && std::equal(first.begin(), first.end(), cells.begin())) return cells;
  }
  return {};
}

bool isNumber(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0';
}

std::string markdownEscaped(std::string text) {
  for (std::size_t i = text.find('|'); i != std::string::npos; i = text.find('|', i + 2)) text.insert(i, "\\");
  return text;
}

TEST_F(SimulatedSession, CompareGoesOnPastSessionsThatCannotBeRead) {
  const fs::path good = copy("compare-good"), damaged = copy("compare-damaged");
  truncateFile(damaged / "scans" / "002.pcd", 0.5);
  const fs::path missing = scratch("compare-missing") / "no|such";  // its name must not break the table
  const fs::path out = scratch("compare-partial");
  CommandRun r = tilam("compare " + quoted(good) + " " + quoted(damaged) + " " + quoted(missing) +
                       " --no-ablations --convergence-errors 0.2 --markdown " + quoted(out / "compare.md") +
                       " --json " + quoted(out / "compare.json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("6 of 9 runs failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("002.pcd"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "compare.md"), r.out);

  const std::string missing_cell = markdownEscaped(missing.string());
  for (const std::string method : {"tilam", "icp-slam", "odometry"}) {
    const std::vector<std::string> ok = markdownRow(r.out, {good.string(), method});
    ASSERT_EQ(ok.size(), 14u) << method << "\n" << r.out;
    EXPECT_TRUE(isNumber(ok[4])) << "mean d of " << method << ": " << ok[4];
    const std::vector<std::string> truncated = markdownRow(r.out, {damaged.string(), method});
    ASSERT_EQ(truncated.size(), 14u) << method << "\n" << r.out;
    EXPECT_EQ(truncated[2].rfind("failed: ", 0), 0u) << truncated[2];
    EXPECT_NE(truncated[2].find("002.pcd"), std::string::npos) << truncated[2];
    const std::vector<std::string> absent = markdownRow(r.out, {missing_cell, method});
    ASSERT_EQ(absent.size(), 14u) << method << "\n" << r.out;
    EXPECT_NE(absent[2].find(missing_cell), std::string::npos) << absent[2];
    // The mean is the good session's run, and says that two runs of the method failed.
    const std::vector<std::string> mean = markdownRow(r.out, {method});
    ASSERT_EQ(mean.size(), 10u) << method << "\n" << r.out;
    EXPECT_EQ(mean[1], ok[4]) << method;
    EXPECT_EQ(mean[9], "2") << method;
  }
  const std::string table3 = r.out.substr(std::min(r.out.find("Table 3"), r.out.size()));
  EXPECT_NE(table3.find("| " + good.string() + " | "), std::string::npos) << r.out;
  EXPECT_EQ(table3.find(damaged.string()), std::string::npos) << r.out;

  const nlohmann::json all = nlohmann::json::parse(slurp(out / "compare.json"));
  ASSERT_TRUE(all.is_array());
  ASSERT_EQ(all.size(), 9u);
  std::size_t reports = 0, failed = 0;
  for (const nlohmann::json& entry : all) {
    if (entry.value("failed", false)) {
      ++failed;
      const std::string session = entry.value("session", "");
      EXPECT_TRUE(session == damaged.string() || session == missing.string()) << entry.dump();
      EXPECT_FALSE(entry.value("variant", "").empty()) << entry.dump();
      if (session == damaged.string()) {
        EXPECT_NE(entry.value("error", "").find("002.pcd"), std::string::npos) << entry.dump();
      }
    } else {
      ++reports;
      EXPECT_EQ(entry.value("session_dir", ""), good.string()) << entry.value("variant", "");
      EXPECT_EQ(entry["table1_marker_errors"]["scored"], 12) << entry.value("variant", "");
    }
  }
  EXPECT_EQ(reports, 3u);
  EXPECT_EQ(failed, 6u);
  EXPECT_TRUE(fs::exists(good / "results" / "odometry" / "report.json"));
}

TEST_F(SimulatedSession, CompareReportsTheOneRunThatFailedAndKeepsTheSessionsOthers) {
  // Only the paper's terrain model follows the planned path: 1 km off the ground it finds no triangles, and the
  // --terrain paper ablation fails where every other run of the session works.
  const fs::path good = copy("compare-good"), off_path = copy("compare-off-path");
  nlohmann::json manifest = nlohmann::json::parse(slurp(off_path / "session.json"));
  for (nlohmann::json& point : manifest["planned_path_W"]) point[1] = point[1].get<double>() + 1000.0;
  std::ofstream(off_path / "session.json", std::ios::binary) << manifest.dump(2);
  const fs::path out = scratch("compare-one-failed");
  CommandRun r = tilam("compare " + quoted(good) + " " + quoted(off_path) +
                       " --methods tilam --no-convergence --json " + quoted(out / "compare.json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("1 of 6 runs failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tilam-paper-terrain failed"), std::string::npos) << r.err;

  const std::vector<std::string> paper = markdownRow(r.out, {off_path.string(), "tilam-paper-terrain"});
  ASSERT_EQ(paper.size(), 14u) << r.out;
  EXPECT_EQ(paper[2].rfind("failed: ", 0), 0u) << paper[2];
  EXPECT_NE(paper[2].find("triangles"), std::string::npos) << paper[2];
  for (const std::string variant : {"tilam", "tilam-no-terrain-update"}) {
    const std::vector<std::string> ok = markdownRow(r.out, {off_path.string(), variant});
    ASSERT_EQ(ok.size(), 14u) << variant << "\n" << r.out;
    EXPECT_TRUE(isNumber(ok[4])) << variant << ": " << ok[4];
    const std::vector<std::string> mean = markdownRow(r.out, {variant});
    ASSERT_EQ(mean.size(), 10u) << variant << "\n" << r.out;
    EXPECT_EQ(mean[9], "0") << variant;
  }
  // The ablation's mean is its one successful run.
  const std::vector<std::string> mean = markdownRow(r.out, {"tilam-paper-terrain"});
  ASSERT_EQ(mean.size(), 10u) << r.out;
  EXPECT_EQ(mean[1], markdownRow(r.out, {good.string(), "tilam-paper-terrain"}).at(4));
  EXPECT_EQ(mean[8].substr(mean[8].size() - 4), "of 1") << mean[8];
  EXPECT_EQ(mean[9], "1");

  const nlohmann::json all = nlohmann::json::parse(slurp(out / "compare.json"));
  ASSERT_EQ(all.size(), 6u);
  std::size_t failed = 0;
  for (const nlohmann::json& entry : all) {
    if (!entry.value("failed", false)) continue;
    ++failed;
    EXPECT_EQ(entry.value("session", ""), off_path.string());
    EXPECT_EQ(entry.value("variant", ""), "tilam-paper-terrain");
  }
  EXPECT_EQ(failed, 1u);
  EXPECT_TRUE(fs::exists(off_path / "results" / "tilam-no-terrain-update" / "report.json"));
  EXPECT_FALSE(fs::exists(off_path / "results" / "tilam-paper-terrain"));
}

TEST_F(SimulatedSession, ProcessBadInputsExitWithTheInputNamed) {
  const fs::path missing = scratch("process-missing") / "nothing";
  CommandRun r = tilam("process '" + missing.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;
  EXPECT_EQ(tilam("process '" + dir_.string() + "' --method slam").exit_code, 2);
  EXPECT_EQ(tilam("process '" + dir_.string() + "' --terrain mesh").exit_code, 2);
  EXPECT_EQ(tilam("process '" + dir_.string() + "' --init-error 0.1,0.2").exit_code, 2);
  // A search radius that is negative, not a number or absurdly large is refused before any work, the option named.
  for (const char* bad : {"-1", "nan", "inf", "1e9"}) {
    CommandRun search = tilam("process '" + dir_.string() + "' --no-convergence --init-search " + bad);
    EXPECT_EQ(search.exit_code, 1) << bad;
    EXPECT_NE(search.err.find("--init-search: the search radius must be"), std::string::npos) << search.err;
  }
  EXPECT_EQ(tilam("process '" + dir_.string() + "' --init-search two").exit_code, 2);
  CommandRun window = tilam("process '" + dir_.string() + "' --no-convergence --init-search 1 --init-search-window 0");
  EXPECT_EQ(window.exit_code, 1);
  EXPECT_NE(window.err.find("--init-search-window"), std::string::npos) << window.err;
  EXPECT_EQ(tilam("process").exit_code, 2);
  // A damaged scan stops the run with the file named; no results directory appears.
  const fs::path damaged = copy("process-damaged");
  truncateFile(damaged / "scans" / "002.pcd", 0.5);
  CommandRun bad = tilam("process '" + damaged.string() + "' --no-convergence");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("002.pcd"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(damaged / "results" / "tilam"));
}

tilam::Trajectory readTrajectory(const fs::path& path) {
  tilam::Result<tilam::Trajectory> t = tilam::readTum(path);
  EXPECT_TRUE(t.isOk()) << t.message();
  return t.isOk() ? *t : tilam::Trajectory{};
}

TEST_F(SimulatedSession, ExportWritesEveryFormatAndTheReadersOpenIt) {
  const fs::path s = copy("export");
  ASSERT_EQ(tilam("process '" + s.string() + "' --no-convergence").exit_code, 0);
  const fs::path results = s / "results" / "tilam", out = scratch("export-out");
  const std::string session = "export " + quoted(s);
  CommandRun a = tilam(session + " --map " + quoted(out / "map.pcd") + " --trajectory " + quoted(out / "t.tum") +
                       " --report " + quoted(out / "report.md"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  CommandRun b = tilam(session + " --map " + quoted(out / "map.ply") + " --trajectory " + quoted(out / "t.kitti") +
                       " --terrain " + quoted(out / "terrain"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  CommandRun c = tilam(session + " --map " + quoted(out / "map.xyz") + " --trajectory " + quoted(out / "t.csv") +
                       " --report " + quoted(out / "report.json"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  CommandRun d = tilam(session + " --trajectory " + quoted(out / "00.txt") + " --trajectory-format kitti");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NE(b.out.find("terrain: 3 models"), std::string::npos) << b.out;

  // The map: every format keeps the points and intensities; PCD also the scan index and the ground split.
  const tilam::PointCloud map = readCloud(results / "map.pcd");
  ASSERT_GT(map.size(), 10000u);
  const tilam::PointCloud pcd = readCloud(out / "map.pcd");
  EXPECT_EQ(pcd.points, map.points);
  EXPECT_EQ(pcd.intensity, map.intensity);
  EXPECT_EQ(pcd.line, map.line);
  EXPECT_EQ(pcd.label, map.label);
  EXPECT_NE(slurp(out / "map.pcd").find("ground"), std::string::npos);
  for (const char* name : {"map.ply", "map.xyz"}) {
    const tilam::PointCloud other = readCloud(out / name);
    EXPECT_EQ(other.points, map.points) << name;
    EXPECT_EQ(other.intensity, map.intensity) << name;
  }

  // The trajectory, as tilam process wrote it.
  const tilam::Trajectory trajectory = readTrajectory(results / "trajectory.tum");
  ASSERT_GT(trajectory.size(), 100u);
  const tilam::Trajectory tum = readTrajectory(out / "t.tum");
  ASSERT_EQ(tum.size(), trajectory.size());
  for (std::size_t i = 0; i < tum.size(); ++i) {
    ASSERT_EQ(tum[i].t_s, trajectory[i].t_s) << i;
    ASSERT_EQ(tum[i].T_W_B.translation(), trajectory[i].T_W_B.translation()) << i;
    ASSERT_TRUE(tum[i].T_W_B.linear().isApprox(trajectory[i].T_W_B.linear(), 1e-14)) << i;
  }
  const std::string kitti = slurp(out / "t.kitti");
  EXPECT_EQ(slurp(out / "00.txt"), kitti);
  std::istringstream kitti_lines(kitti);
  std::size_t k = 0;
  for (std::string line; std::getline(kitti_lines, line); ++k) {
    ASSERT_LT(k, trajectory.size());
    const std::vector<double> v = numbers(line);
    ASSERT_EQ(v.size(), 12u) << line;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 4; ++col)
        ASSERT_EQ(v[static_cast<std::size_t>(4 * r + col)], trajectory[k].T_W_B.matrix()(r, col)) << k;
  }
  EXPECT_EQ(k, trajectory.size());
  const std::string csv = slurp(out / "t.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg");
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), trajectory.size() + 1);

  // The terrain models: the same grids, each with its PNGs, the height TIFF and its world file.
  for (const char* scan : {"000", "002", "004"}) {
    const std::string name = std::string(scan) + ".json";
    tilam::Result<tilam::SurfaceTerrainModel> original = tilam::readSurfaceTerrainModel(results / "terrain" / name);
    tilam::Result<tilam::SurfaceTerrainModel> exported = tilam::readSurfaceTerrainModel(out / "terrain" / name);
    ASSERT_TRUE(original.isOk()) << original.message();
    ASSERT_TRUE(exported.isOk()) << exported.message();
    EXPECT_EQ(exported->grid().height_m, original->grid().height_m) << scan;
    EXPECT_EQ(exported->grid().state, original->grid().state) << scan;
    for (const char* suffix : {".png", "-slope.png", ".tfw"})
      EXPECT_TRUE(fs::exists(out / "terrain" / (std::string(scan) + suffix))) << scan << suffix;
    EXPECT_EQ(slurp(out / "terrain" / (std::string(scan) + ".tif")).substr(0, 4), std::string("II*\0", 4)) << scan;
  }

  // The report, byte for byte.
  EXPECT_EQ(slurp(out / "report.md"), slurp(results / "report.md"));
  EXPECT_EQ(slurp(out / "report.json"), slurp(results / "report.json"));

  // An existing output is kept without --force, and nothing else is written either.
  std::ofstream(out / "report.md", std::ios::binary | std::ios::trunc) << "mine";
  CommandRun kept = tilam(session + " --map " + quoted(out / "new.pcd") + " --report " + quoted(out / "report.md"));
  EXPECT_EQ(kept.exit_code, 1);
  EXPECT_NE(kept.err.find((out / "report.md").string() + ": exists (use --force"), std::string::npos) << kept.err;
  EXPECT_EQ(slurp(out / "report.md"), "mine");
  EXPECT_FALSE(fs::exists(out / "new.pcd"));
  CommandRun kept_terrain = tilam(session + " --terrain " + quoted(out / "terrain"));
  EXPECT_EQ(kept_terrain.exit_code, 1);
  EXPECT_NE(kept_terrain.err.find("000.json: exists"), std::string::npos) << kept_terrain.err;
  CommandRun forced = tilam(session + " --report " + quoted(out / "report.md") + " --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(slurp(out / "report.md"), slurp(results / "report.md"));

  // Results of a method that was not run: the error names the directory and what is there.
  CommandRun method = tilam(session + " --method icp-slam --map " + quoted(out / "icp.pcd"));
  EXPECT_EQ(method.exit_code, 1);
  EXPECT_NE(method.err.find((s / "results" / "icp-slam").string()), std::string::npos) << method.err;
  EXPECT_NE(method.err.find("tilam process"), std::string::npos) << method.err;
  EXPECT_NE(method.err.find("results there: tilam"), std::string::npos) << method.err;
  EXPECT_FALSE(fs::exists(out / "icp.pcd"));
}

TEST_F(SimulatedSession, ExportWithoutResultsSaysToProcessFirst) {
  const fs::path out = scratch("export-none") / "map.pcd";
  CommandRun r = tilam("export " + quoted(dir_) + " --map " + quoted(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((dir_ / "results" / "tilam").string() + ": no results"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("run 'tilam process"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  CommandRun missing = tilam("export /nonexistent/tilam-session --map " + quoted(out));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/tilam-session"), std::string::npos) << missing.err;
}

TEST(CliExport, UsageErrorsExitTwoBeforeTheSessionIsRead) {
  const std::string session = "export /nonexistent/tilam-session";
  EXPECT_EQ(tilam(session).exit_code, 2);               // no output
  EXPECT_EQ(tilam("export --map m.pcd").exit_code, 2);  // SESSION missing
  EXPECT_EQ(tilam(session + " --map m.bin").exit_code, 2);
  EXPECT_EQ(tilam(session + " --trajectory t.txt").exit_code, 2);  // TUM or KITTI?
  EXPECT_EQ(tilam(session + " --trajectory t.tum --trajectory-format g2o").exit_code, 2);
  EXPECT_EQ(tilam(session + " --trajectory-format kitti").exit_code, 2);
  EXPECT_EQ(tilam(session + " --report r.html").exit_code, 2);
  EXPECT_EQ(tilam(session + " --method ../x --map m.pcd").exit_code, 2);
  CommandRun help = tilam("export --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* word : {"--map", "--trajectory", "--terrain", "--report", "--force", ".kitti", "NNN.tif"})
    EXPECT_NE(help.out.find(word), std::string::npos) << word << "\n" << help.out;
}

// `tilam bench startup` times whole processes: each must have produced a transform near the koide3
// reference (both sides did the real work), and the JSON carries every series and the targets.
TEST(CliBench, StartupBenchTimesTilamAndThePclProcessOnTheSameWork) {
  TILAM_REQUIRE_REAL_DATA("koide3-gicp-pair");
  const fs::path json = scratch("startup") / "startup.json";
  CommandRun r = tilam("bench startup --data " + tilam::test::quoted(kData) + " --repeats 1 --pcl-repeats 1 --json " +
                       tilam::test::quoted(json));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json doc = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(doc.at("bench"), "startup");
  ASSERT_EQ(doc.at("series").size(), 3u);
  for (const auto& s : doc.at("series")) {
    EXPECT_EQ(s.at("runs").get<int>(), 1) << s.dump();
    EXPECT_GT(s.at("median_s").get<double>(), 0.0) << s.dump();
  }
  EXPECT_EQ(doc.at("series").at(2).at("name"), "pcl-gicp process");
  // Both within 5 cm of small_gicp's result (the two published references differ by 2 cm).
  EXPECT_LT(doc.at("merge_error_vs_reference").at("translation_m").get<double>(), 0.05) << doc.dump();
  EXPECT_LT(doc.at("pcl_error_vs_reference").at("translation_m").get<double>(), 0.05) << doc.dump();
  const double speedup = doc.at("merge_speedup_vs_pcl_process").get<double>();
  EXPECT_GT(speedup, 0.0);
  EXPECT_EQ(doc.at("targets").at("merge_50x_faster_than_pcl_process").get<bool>(), speedup >= 50.0);
}

// `tilam bench registration --help` is the help of tilam-bench-peers registration, which carries the peers.
TEST(CliBench, RegistrationHelpComesFromTheBenchPeers) {
  CommandRun r = tilam("bench registration --help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--cases"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tilam-bench-peers"), std::string::npos) << r.out;
}

}  // namespace

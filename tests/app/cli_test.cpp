// The tilam command line, run as a subprocess: exit codes, messages, determinism, bad sessions.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct CommandRun {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ctest runs each case as its own process, in parallel: every case works in a directory of its own.
fs::path caseDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return fs::path(TILAM_TEST_OUTPUT_DIR) / (std::string(info->test_suite_name()) + "." + info->name());
}

fs::path scratch(const std::string& name) {
  const fs::path dir = caseDir() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs `tilam ARGS` with stdout and stderr captured in files next to the test's scratch dir.
CommandRun tilam(const std::string& args) {
  const fs::path dir = caseDir();
  fs::create_directories(dir);
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd =
      std::string("'") + TILAM_CLI + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CommandRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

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
  EXPECT_NE(text.find("\"bench\": \"simulate\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"threads\": 1"), std::string::npos) << text;
  EXPECT_NE(text.find("\"median_s\""), std::string::npos) << text;
  EXPECT_NE(r.out.find("rays/s"), std::string::npos) << r.out;
}

const fs::path kData = TILAM_SHARED_DATA_DIR;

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
  const fs::path dir = kData / "libpointmatcher-car-pair";
  const fs::path out = scratch("far") / "T.txt";
  CommandRun r = tilam("merge '" + (dir / "car_cloud401.csv").string() + "' '" + (dir / "car_cloud400.csv").string() +
                       "' --init-pose 500 0 0 0 0 0 --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("reject"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliMerge, BadInputsNameTheFileOrOption) {
  const fs::path car = kData / "libpointmatcher-car-pair" / "car_cloud400.csv";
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

}  // namespace

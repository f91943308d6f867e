#pragma once
// Fixtures for the io tests: scratch directories under TILAM_TEST_OUTPUT_DIR, files as strings, and
// seeded, float-exact sessions (PCD stores 32-bit floats, so scan values are floats to round-trip exactly).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "tilam/core/rotation.h"
#include "tilam/core/session.h"

namespace tilam::test {

namespace fs = std::filesystem;

/// A fresh, empty directory for the running test: TILAM_TEST_OUTPUT_DIR/<suite>.<test>.
inline fs::path freshDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

inline std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Every regular file below `dir`, by relative path, with its bytes.
inline std::map<std::string, std::string> readTree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) files[fs::relative(entry.path(), dir).string()] = readText(entry.path());
  return files;
}

/// Names of the entries of a directory.
inline std::vector<std::string> listDir(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// 1-based line of the first occurrence of `needle` in `text` (0 when absent).
inline std::size_t lineOf(const std::string& text, const std::string& needle) {
  const std::size_t pos = text.find(needle);
  if (pos == std::string::npos) return 0;
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

/// A value that is exactly a float. The volatile is deliberate: GCC 12.2 at -O2 drops the rounding of
/// (double)(float)x when its SLP vectoriser pairs two such conversions (wrong code, seen on this machine).
inline double floatExact(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}
/// Each coordinate rounded to a float.
inline Eigen::Vector3d floatExact(const Eigen::Vector3d& p) {
  return Eigen::Vector3d(floatExact(p.x()), floatExact(p.y()), floatExact(p.z()));
}

/// A scan of n returns with float-exact raw values; cloud_L from eq. 1-3, rounded to floats.
inline Scan makeRawScan(std::mt19937& rng, std::size_t n, ScanAngleConvention convention, bool labels) {
  std::uniform_real_distribution<double> range(0.5, 20.0), beam(-0.8, 0.5), turntable(0.0, M_PI);
  std::uniform_int_distribution<int> intensity(0, 255), label(-1, 1);
  Scan scan;
  scan.raw.convention = convention;
  for (std::size_t i = 0; i < n; ++i) {
    RawMeasurement m;
    m.range_m = floatExact(range(rng));
    m.beam_rad = floatExact(beam(rng));
    m.turntable_rad = floatExact(turntable(rng));
    m.intensity = static_cast<float>(intensity(rng));
    m.line = static_cast<std::int32_t>(i / 10);
    scan.raw.measurements.push_back(m);
  }
  scan.cloud_L = laserPointsFromRaw(scan.raw);
  for (auto& p : scan.cloud_L.points) p = floatExact(p);
  if (labels)
    for (std::size_t i = 0; i < n; ++i) scan.cloud_L.label.push_back(static_cast<PointLabel>(label(rng)));
  return scan;
}

/// A scan with points only (no raw data), optionally labelled.
inline Scan makeCloudScan(std::mt19937& rng, std::size_t n, bool labels) {
  std::uniform_real_distribution<double> coordinate(-15.0, 15.0);
  std::uniform_int_distribution<int> label(-1, 1);
  Scan scan;
  for (std::size_t i = 0; i < n; ++i) {
    scan.cloud_L.points.emplace_back(floatExact(coordinate(rng)), floatExact(coordinate(rng)),
                                     floatExact(coordinate(rng)));
    if (labels) scan.cloud_L.label.push_back(static_cast<PointLabel>(label(rng)));
  }
  return scan;
}

/// A complete session with every part filled, non-default values everywhere, deterministic from `seed`.
inline Session makeSession(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Session s;
  SessionManifest& m = s.manifest;
  m.name = "fixture-" + std::to_string(seed);
  m.source = SessionSource{"io_tests", "unit", 0xFFFFFFFFFFFFFFF0ull + seed % 8,
                           SimulatedConditions{1.0 + 0.25 * (seed % 5), seed % 2 ? "slope" : "constant"}};
  m.robot.footprint_length_m = 0.2 + 0.01 * u(rng) + 0.05;
  m.robot.footprint_width_m = 0.41;
  m.robot.T_B_L = makeTransform(Eigen::Vector3d(0.1 + 0.01 * u(rng), 0.0, 0.45), EulerZYX{0.03, -0.02, 0.01});
  m.laser.convention = ScanAngleConvention::PaperText;
  m.laser.model = "LMS200 \"fixture\"";
  m.laser.range_max_m = 25.0 + u(rng);
  m.laser.beam_step_deg = 1.0;
  m.imu.rate_hz = 20.0;
  m.imu.rate_bias_rad_s = 0.0005 * (1.5 + u(rng));
  m.odometry.slip_fraction = 0.05;
  m.nominal_speed_m_s = 0.1 + 0.01 * u(rng);
  for (int i = 0; i < 4; ++i) m.planned_path_W.emplace_back(3.0 * i + u(rng), 2.0 * u(rng));

  s.scans.push_back(makeRawScan(rng, 120, m.laser.convention, /*labels=*/true));
  s.scans.push_back(makeCloudScan(rng, 57, /*labels=*/false));
  s.scans.push_back(makeRawScan(rng, 33, m.laser.convention, /*labels=*/false));
  for (std::size_t i = 0; i < s.scans.size(); ++i) {
    ScanRecord r;
    r.t_s = 10.0 * static_cast<double>(i) + 0.1 * (1.0 + u(rng));
    r.duration_s = 4.8 + 0.1 * u(rng);
    m.scans.push_back(r);
  }

  for (int k = 0; k < 60; ++k) {
    ImuSample imu;
    imu.t_s = 0.1 * k + 0.01 * (1.0 + u(rng)) / 3.0;
    imu.attitude = EulerZYX{M_PI * u(rng), 0.3 * u(rng), 0.2 * u(rng)};
    imu.rate_B_rad_s = Eigen::Vector3d(u(rng), u(rng), 1e-7 * u(rng));
    s.imu.push_back(imu);
    s.odometry.push_back(OdometrySample{imu.t_s + 0.001, 0.1 + 0.01 * u(rng)});
  }
  for (int k = 0; k < 20; ++k) {
    StampedPose pose;
    pose.t_s = 0.25 * k;
    pose.T_W_B = makeTransform(Eigen::Vector3d(0.1 * k + u(rng), u(rng), 0.01 * u(rng)),
                               EulerZYX{M_PI * u(rng), 0.2 * u(rng), 0.1 * u(rng)});
    s.ground_truth.push_back(pose);
  }
  for (int k = 0; k < 5; ++k) s.markers.push_back(Marker{3.0 * k + 0.5, Eigen::Vector3d(u(rng), u(rng), u(rng))});
  return s;
}

/// Expects two scans to be equal value by value (exactly).
inline void expectSameScan(const Scan& a, const Scan& b) {
  ASSERT_EQ(a.cloud_L.size(), b.cloud_L.size());
  for (std::size_t i = 0; i < a.cloud_L.size(); ++i)
    ASSERT_EQ(a.cloud_L.points[i], b.cloud_L.points[i]) << "point " << i;
  EXPECT_EQ(a.cloud_L.intensity, b.cloud_L.intensity);
  EXPECT_EQ(a.cloud_L.line, b.cloud_L.line);
  EXPECT_EQ(a.cloud_L.label, b.cloud_L.label);
  ASSERT_EQ(a.raw.measurements.size(), b.raw.measurements.size());
  if (!a.raw.measurements.empty()) {
    EXPECT_EQ(a.raw.convention, b.raw.convention);
  }
  for (std::size_t i = 0; i < a.raw.measurements.size(); ++i) {
    const RawMeasurement& x = a.raw.measurements[i];
    const RawMeasurement& y = b.raw.measurements[i];
    ASSERT_EQ(x.range_m, y.range_m) << i;
    ASSERT_EQ(x.beam_rad, y.beam_rad) << i;
    ASSERT_EQ(x.turntable_rad, y.turntable_rad) << i;
    ASSERT_EQ(x.intensity, y.intensity) << i;
    ASSERT_EQ(x.line, y.line) << i;
  }
}

}  // namespace tilam::test

#include "bench_peers/registration_cases.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tilam/core/rotation.h"
#include "tilam/core/session.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/transform_file.h"

namespace tilam::cli::bench {
namespace {

namespace fs = std::filesystem;

// Reads the case's two clouds.
Status readPair(RegistrationCase& c, const fs::path& target, const fs::path& source) {
  for (const auto& [path, cloud] : {std::pair{target, &c.target}, std::pair{source, &c.source}}) {
    Result<LoadedCloud> loaded = readPointCloud(path);
    if (!loaded) return loaded.error();
    *cloud = std::move(loaded->cloud);
  }
  return Status::ok();
}

// A row-major 3x4 or 4x4 matrix from numbers.
Eigen::Isometry3d fromRowMajor(const std::vector<double>& v, std::size_t offset) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = v[offset + static_cast<std::size_t>(4 * r + c)];
  }
  Eigen::Isometry3d T;
  T.matrix() = M;
  return T;
}

Result<Eigen::Isometry3d> rigid(const Eigen::Isometry3d& T, const std::string& what) {
  Result<Eigen::Matrix3d> R = nearestRotation(T.linear(), 1e-4, what);
  if (!R) return R.error();
  Eigen::Isometry3d out = T;
  out.linear() = *R;
  return out;
}

std::vector<double> numbersOf(const std::string& line) {
  std::string cleaned = line;
  for (char& c : cleaned) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(cleaned);
  std::vector<double> values;
  for (std::string token; in >> token;) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() && *end == '\0') values.push_back(v);
  }
  return values;
}

Result<RegistrationCase> koide3(const fs::path& data) {
  const fs::path dir = data / "koide3-gicp-pair";
  RegistrationCase c;
  c.name = "koide3";
  c.description = "koide3-gicp-pair: 251371071.pcd into 251370668.pcd, reference small_gicp T_target_source";
  TILAM_RETURN_IF_ERROR(readPair(c, dir / "251370668.pcd", dir / "251371071.pcd"));
  auto reference = readTransformFile(dir / "small_gicp_T_target_source.txt");
  if (!reference) return reference.error();
  auto fast_gicp = readTransformFile(dir / "fast_gicp_relative.txt");
  if (!fast_gicp) return fast_gicp.error();
  c.T_reference = *reference;
  c.other_references = {{"fast_gicp", *fast_gicp}};
  return c;
}

Result<RegistrationCase> car(const fs::path& data) {
  const fs::path dir = data / "libpointmatcher-car-pair";
  RegistrationCase c;
  c.name = "car";
  c.description = "libpointmatcher-car-pair: car_cloud401 into car_cloud400, reference gT of carCloudList.csv";
  TILAM_RETURN_IF_ERROR(readPair(c, dir / "car_cloud400.csv", dir / "car_cloud401.csv"));
  auto list = readWholeFile(dir / "carCloudList.csv");
  if (!list) return list.error();
  std::istringstream lines(*list);
  bool found = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("car_cloud401.csv", 0) != 0) continue;
    auto T =
        parseTransform(line.substr(line.find(',') + 1), (dir / "carCloudList.csv").string() + ", car_cloud401.csv row");
    if (!T) return T.error();
    c.T_reference = *T;
    found = true;
  }
  if (!found) return Error((dir / "carCloudList.csv").string() + ": no row for car_cloud401.csv");
  // libpointmatcher's documented icp_simple result (doc/BasicRegistration.md), quoted in the data README.
  Eigen::Isometry3d documented;
  documented.matrix() << 0.981598, 0.170036, -0.0869051, 0.0730435, -0.153273, 0.973006, 0.17253, 0.192502, 0.113896,
      -0.156035, 0.981163, -0.0353594, 0, 0, 0, 1;
  auto icp_simple = rigid(documented, "libpointmatcher icp_simple result");
  if (!icp_simple) return icp_simple.error();
  c.other_references = {{"libpointmatcher icp_simple", *icp_simple}};
  return c;
}

// KITTI odometry seq 00 velodyne -> cam0 calibration (the data README quotes it).
Eigen::Isometry3d kittiTr() {
  Eigen::Isometry3d Tr = Eigen::Isometry3d::Identity();
  Tr.matrix().topRows<3>() << 4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02,
      -7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02, 9.999738645903e-01,
      4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01;
  return Tr;
}

Result<std::vector<RegistrationCase>> kitti(const fs::path& data, const std::vector<int>& pairs) {
  const fs::path dir = data / "kitti00-semantickitti-6frames";
  const fs::path poses_file = dir / "poses_00_first6_with_time.txt";
  auto text = readWholeFile(poses_file);
  if (!text) return text.error();
  std::vector<Eigen::Isometry3d> P;
  std::istringstream lines(*text);
  int line_number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++line_number;
    const std::vector<double> v = numbersOf(line);
    if (v.size() != 13)
      return Error(poses_file.string() + ":" + std::to_string(line_number) + ": expected 13 numbers, found " +
                   std::to_string(v.size()));
    auto T = rigid(fromRowMajor(v, 1), poses_file.string() + ":" + std::to_string(line_number));
    if (!T) return T.error();
    P.push_back(*T);
  }
  const Eigen::Isometry3d Tr = kittiTr();
  std::vector<RegistrationCase> cases;
  for (int a : pairs) {
    const int b = a + 1;
    if (b >= static_cast<int>(P.size())) return Error(poses_file.string() + ": no pose for frame " + std::to_string(b));
    char name_a[16], name_b[16];
    std::snprintf(name_a, sizeof(name_a), "%06d.bin", a);
    std::snprintf(name_b, sizeof(name_b), "%06d.bin", b);
    RegistrationCase c;
    c.name = "kitti-" + std::to_string(a) + "-" + std::to_string(b);
    c.description = std::string("KITTI 00: ") + name_b + " into " + name_a + ", reference Tr^-1 P_a^-1 P_b Tr";
    TILAM_RETURN_IF_ERROR(readPair(c, dir / name_a, dir / name_b));
    c.T_reference = Tr.inverse() * P[static_cast<std::size_t>(a)].inverse() * P[static_cast<std::size_t>(b)] * Tr;
    cases.push_back(std::move(c));
  }
  return cases;
}

// Two consecutive TILAM scans of the simulated paper run (6 m apart), in their laser frames, with an
// initial guess as the EKF would give it: off by 0.15 m and 1.5 deg of yaw (and a little pitch/roll).
Result<RegistrationCase> simulatedPair() {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper-tilam", 1);
  if (!config) return config.error();
  Result<Session> session = sim::simulate(*config);
  if (!session) return session.error();
  const auto T_W_B0 = groundTruthScanPose(*session, 0), T_W_B1 = groundTruthScanPose(*session, 1);
  if (!T_W_B0 || !T_W_B1) return Error("simulated session: no ground truth at the scan times");
  const Eigen::Isometry3d& T_B_L = session->manifest.robot.T_B_L;
  RegistrationCase c;
  c.name = "sim-paper";
  c.description = "simulated paper scenario, seed 1: scan 1 into scan 0 (6 m apart), EKF-like initial guess";
  c.target = session->scans[0].cloud_L;
  c.source = session->scans[1].cloud_L;
  c.T_reference = (*T_W_B0 * T_B_L).inverse() * (*T_W_B1 * T_B_L);
  const Eigen::Isometry3d error =
      makeTransform({0.12, -0.09, 0.03}, {1.5 * M_PI / 180.0, 0.3 * M_PI / 180.0, -0.3 * M_PI / 180.0});
  c.T_init = c.T_reference * error;
  return c;
}

}  // namespace

std::vector<std::string> registrationCaseNames() {
  return {"koide3", "car", "kitti-0-1", "kitti-1-2", "kitti-2-3", "kitti-3-4", "kitti-4-5", "sim-paper"};
}

Result<std::vector<RegistrationCase>> loadRegistrationCases(const fs::path& data_dir,
                                                            const std::vector<std::string>& names) {
  std::vector<RegistrationCase> cases;
  for (const std::string& name : names) {
    if (name == "koide3" || name == "car" || name == "sim-paper") {
      auto c = name == "koide3" ? koide3(data_dir) : name == "car" ? car(data_dir) : simulatedPair();
      if (!c) return c.error();
      cases.push_back(std::move(*c));
      continue;
    }
    std::vector<int> pairs;
    if (name == "kitti") {
      pairs = {0, 1, 2, 3, 4};
    } else if (name.size() == 9 && name.rfind("kitti-", 0) == 0 && name[7] == '-' && name[6] >= '0' && name[6] <= '4' &&
               name[8] == name[6] + 1) {
      pairs = {name[6] - '0'};
    } else {
      std::string valid;
      for (const std::string& n : registrationCaseNames()) valid += " " + n;
      return Error("unknown case '" + name + "'; cases: kitti" + valid);
    }
    auto k = kitti(data_dir, pairs);
    if (!k) return k.error();
    for (RegistrationCase& c : *k) cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace tilam::cli::bench

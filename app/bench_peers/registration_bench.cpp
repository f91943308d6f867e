#include "bench_peers/registration_bench.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_peers/pcl_peers.h"
#include "bench_peers/registration_cases.h"
#include "cli/bench/timing.h"
#include "cli/console.h"
#include "cli/registration_json.h"
#include "tilam/core/registration/registration.h"
#include "tilam/core/rotation.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/transform_file.h"

namespace tilam::cli::bench {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

constexpr double kAccuracyTranslation_m = 0.03;  // accurate: within 3 cm and 0.3 deg of the reference
constexpr double kAccuracyRotation_deg = 0.3;

struct Options {
  std::string data_dir = defaultTestDataDir();
  std::string json_out;
  std::vector<std::string> cases = {"koide3", "car", "kitti", "sim-paper"};
  std::vector<std::string> methods;  // empty: all
  int repeats = 5;
  double budget_s = 20.0;  // per method and case: slow peers get fewer runs
  bool scaling = true;
};

enum class Kind { Ours, Pcl, Open3d };

struct Method {
  std::string name;
  Kind kind = Kind::Ours;
  RegistrationSettings ours;
  PclRunSettings pcl;
  std::string open3d_metric;
  double open3d_voxel_m = 0.0;
};

std::vector<Method> allMethods() {
  const RegistrationSettings defaults;
  std::vector<Method> m;
  m.push_back({"tilam-gicp", Kind::Ours, defaults, {}, "", 0.0});
  RegistrationSettings cached = defaults;
  cached.search = NeighborSearch::CachedKdTree;  // the paper's baseline search (Nuechter et al. 2007)
  m.push_back({"tilam-gicp-cached", Kind::Ours, cached, {}, "", 0.0});
  RegistrationSettings p2plane = defaults;
  p2plane.metric = RegistrationMetric::PointToPlane;
  m.push_back({"tilam-p2plane", Kind::Ours, p2plane, {}, "", 0.0});
  RegistrationSettings p2p = defaults;
  p2p.metric = RegistrationMetric::PointToPoint;
  m.push_back({"tilam-p2p", Kind::Ours, p2p, {}, "", 0.0});
  for (PclMethod pm : {PclMethod::Icp, PclMethod::Gicp}) {
    for (double voxel : {0.0, defaults.voxel_size_m}) {
      PclRunSettings s;
      s.method = pm;
      s.voxel_size_m = voxel;
      s.max_correspondence_m = defaults.max_correspondence_m;
      m.push_back({toString(pm) + (voxel > 0.0 ? "-voxel" : "-full"), Kind::Pcl, {}, s, "", 0.0});
    }
  }
  for (const char* metric : {"p2plane", "gicp"})
    m.push_back({std::string("open3d-") + metric + "-voxel", Kind::Open3d, {}, {}, metric, defaults.voxel_size_m});
  return m;
}

struct Run {
  std::vector<double> seconds;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  bool converged = false;
  bool accepted = true;
  std::size_t source_points = 0, target_points = 0;
  json extra = json::object();
  std::string error;
};

// Repeats `once` until `repeats` runs or the budget is spent (at least one run).
template <class Once>
void repeat(const Options& o, Run& run, Once&& once) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < o.repeats; ++i) {
    once();
    if (!run.error.empty()) return;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > o.budget_s) break;
  }
}

Run runOurs(const Options& o, const Method& m, const RegistrationCase& c) {
  Run run;
  repeat(o, run, [&] {
    const auto start = std::chrono::steady_clock::now();
    Result<RegistrationResult> r = registerClouds(c.target, c.source, c.T_init, m.ours);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!r) {
      run.error = r.message();
      return;
    }
    run.seconds.push_back(s);
    run.T = r->T_target_source;
    run.converged = r->converged;
    run.accepted = r->accepted;
    run.source_points = r->num_source_points;
    run.target_points = r->num_target_points;
    run.extra = {{"iterations", r->iterations}, {"inlier_ratio", r->inlier_ratio},
                 {"rms_m", r->rms_m},           {"preprocess_s", r->preprocess_s},
                 {"optimize_s", r->optimize_s}, {"rejection_reason", r->rejection_reason}};
  });
  return run;
}

Run runPclMethod(const Options& o, const Method& m, const RegistrationCase& c) {
  Run run;
  repeat(o, run, [&] {
    const PclRunResult r = runPcl(c.target, c.source, c.T_init, m.pcl);
    run.seconds.push_back(r.seconds);
    run.T = r.T_target_source;
    run.converged = r.converged;
    run.source_points = r.num_source_points;
    run.target_points = r.num_target_points;
    run.extra = {{"rotation_defect", r.rotation_defect}};
  });
  return run;
}

// The Python interpreter that has open3d (Debian's python3-open3d lives in /usr/bin/python3's path).
std::optional<std::string> open3dPython() {
  for (const char* python : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(python) + " -c 'import open3d' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return std::string(python);
  }
  return std::nullopt;
}

// The Open3D script: beside this executable in the build tree, in <prefix>/share/tilam when installed (this
// executable is <prefix>/libexec/tilam/tilam-bench-peers).
fs::path open3dScript() {
  std::error_code ec;
  const fs::path dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path beside = dir / "open3d_registration.py";
  if (fs::exists(beside)) return beside;
  return dir.parent_path().parent_path() / "share" / "tilam" / "open3d_registration.py";
}

Run runOpen3d(const Options& o, const Method& m, const RegistrationCase& c, const std::string& python) {
  Run run;
  char pattern[] = "/tmp/tilam-bench-XXXXXX";
  const char* dir = mkdtemp(pattern);
  if (dir == nullptr) {
    run.error = "cannot create a temporary directory";
    return run;
  }
  const fs::path tmp(dir);
  const fs::path target = tmp / "target.pcd", source = tmp / "source.pcd", init = tmp / "init.txt";
  for (const auto& [path, cloud] : {std::pair{target, &c.target}, std::pair{source, &c.source}}) {
    if (Status s = writePointCloud(path, *cloud); !s) run.error = s.message();
  }
  if (Status s = writeTransformFile(init, c.T_init); !s) run.error = s.message();
  if (run.error.empty()) {
    std::ostringstream cmd;
    cmd << python << " '" << open3dScript().string() << "' '" << target.string() << "' '" << source.string() << "' '"
        << init.string() << "' " << m.open3d_metric << ' ' << m.open3d_voxel_m << ' ' << m.ours.max_correspondence_m
        << ' ' << o.repeats << " 2>&1";
    std::string output;
    if (FILE* pipe = popen(cmd.str().c_str(), "r")) {
      char buffer[4096];
      while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) output += buffer;
      if (pclose(pipe) != 0) run.error = "open3d script failed: " + output.substr(0, 300);
    }
    if (run.error.empty()) {
      try {
        const json j = json::parse(output.substr(output.find('{')));
        run.seconds = j.at("times_s").get<std::vector<double>>();
        Eigen::Matrix4d M;
        for (int r = 0; r < 4; ++r) {
          for (int k = 0; k < 4; ++k) M(r, k) = j.at("T_target_source").at(r).at(k).get<double>();
        }
        run.T.matrix() = M;
        run.converged = true;  // Open3D does not report convergence
        run.source_points = j.at("num_source_points").get<std::size_t>();
        run.target_points = j.at("num_target_points").get<std::size_t>();
        run.extra = {{"fitness", j.at("fitness")}, {"inlier_rmse", j.at("inlier_rmse")}, {"version", j.at("version")}};
      } catch (const std::exception& e) {
        run.error = std::string("cannot read the open3d script's output: ") + e.what();
      }
    }
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return run;
}

bool accurate(const PoseError& e) {
  return e.translation_m <= kAccuracyTranslation_m && e.rotation_deg <= kAccuracyRotation_deg;
}

std::string fixed(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

// Our engine's time against the peers for one case, and whether our performance targets (README) hold.
json caseSummary(const json& methods) {
  std::optional<double> ours, pcl_gicp_full, fastest_accurate_pcl;
  std::string fastest_name;
  for (const json& m : methods) {
    if (m.contains("error")) continue;
    const std::string name = m["method"];
    const double t = m["median_s"];
    if (name == "tilam-gicp") ours = t;
    if (name == "pcl-gicp-full") pcl_gicp_full = t;
    if (name.rfind("pcl-", 0) == 0 && m["accurate"].get<bool>() &&
        (!fastest_accurate_pcl || t < *fastest_accurate_pcl)) {
      fastest_accurate_pcl = t;
      fastest_name = name;
    }
  }
  json s = json::object();
  if (ours && pcl_gicp_full) {
    s["speedup_vs_pcl_gicp_full"] = *pcl_gicp_full / *ours;
    s["target_20x_vs_pcl_gicp_full_met"] = *pcl_gicp_full / *ours >= 20.0;
  }
  if (ours && fastest_accurate_pcl) {
    s["fastest_accurate_pcl"] = fastest_name;
    s["speedup_vs_fastest_accurate_pcl"] = *fastest_accurate_pcl / *ours;
    s["target_3x_vs_fastest_accurate_pcl_met"] = *fastest_accurate_pcl / *ours >= 3.0;
  } else if (ours) {
    s["fastest_accurate_pcl"] = nullptr;
  }
  return s;
}

json runCase(const Options& o, const RegistrationCase& c, const std::vector<Method>& methods,
             const std::optional<std::string>& python) {
  std::cout << "\n"
            << c.name << ": " << c.description << "\n  target " << c.target.size() << " points, source "
            << c.source.size() << " points; initial error "
            << fixed(poseError(c.T_reference, c.T_init).translation_m * 100.0, 1) << " cm, "
            << fixed(poseError(c.T_reference, c.T_init).rotation_deg, 2) << " deg\n";
  std::cout << "  " << std::left << std::setw(22) << "method" << std::right << std::setw(15) << "points s/t"
            << std::setw(10) << "median" << std::setw(20) << "min..max" << std::setw(5) << "n" << std::setw(10)
            << "err cm" << std::setw(10) << "err deg"
            << "  converged\n";
  json results = json::array();
  for (const Method& m : methods) {
    if (m.kind == Kind::Open3d && !python) continue;
    std::cout << "  " << std::left << std::setw(22) << m.name << std::right << std::flush;
    Run run = m.kind == Kind::Ours  ? runOurs(o, m, c)
              : m.kind == Kind::Pcl ? runPclMethod(o, m, c)
                                    : runOpen3d(o, m, c, *python);
    json j = {{"method", m.name}};
    if (!run.error.empty()) {
      std::cout << "  error: " << run.error << "\n";
      j["error"] = run.error;
      results.push_back(j);
      continue;
    }
    const PoseError e = poseError(c.T_reference, run.T);
    const Timing t = summarizeTimes(run.seconds);
    std::cout << std::setw(15) << (std::to_string(run.source_points) + "/" + std::to_string(run.target_points))
              << std::setw(8) << fixed(t.median_s * 1e3, 1) << "ms" << std::setw(20)
              << (fixed(t.min_s * 1e3, 1) + ".." + fixed(t.max_s * 1e3, 1)) << std::setw(5) << run.seconds.size()
              << std::setw(10) << fixed(e.translation_m * 100.0, 2) << std::setw(10) << fixed(e.rotation_deg, 3) << "  "
              << (run.converged ? "yes" : "no") << (run.accepted ? "" : " (rejected)") << "\n";
    j["runs"] = run.seconds.size();
    j["median_s"] = t.median_s;
    j["min_s"] = t.min_s;
    j["max_s"] = t.max_s;
    j["times_s"] = run.seconds;
    j["source_points_used"] = run.source_points;
    j["target_points_used"] = run.target_points;
    j["error_vs_reference"] = poseErrorJson(e);
    j["accurate"] = accurate(e);
    json others = json::object();
    for (const auto& [name, T] : c.other_references) others[name] = poseErrorJson(poseError(T, run.T));
    j["error_vs_other_references"] = others;
    j["converged"] = run.converged;
    j["accepted"] = run.accepted;
    j["T_target_source"] = matrixJson(run.T);
    j["details"] = run.extra;
    results.push_back(j);
  }
  json out = {{"name", c.name},
              {"description", c.description},
              {"target_points", c.target.size()},
              {"source_points", c.source.size()},
              {"initial_error", poseErrorJson(poseError(c.T_reference, c.T_init))},
              {"methods", results}};
  out["summary"] = caseSummary(results);
  const json& s = out["summary"];
  std::vector<std::string> notes;
  if (s.contains("speedup_vs_pcl_gicp_full"))
    notes.push_back(fixed(s["speedup_vs_pcl_gicp_full"], 1) + "x faster than pcl-gicp-full");
  if (s.contains("speedup_vs_fastest_accurate_pcl"))
    notes.push_back(fixed(s["speedup_vs_fastest_accurate_pcl"], 1) + "x faster than " +
                    s["fastest_accurate_pcl"].get<std::string>() + ", the fastest PCL run within 3 cm / 0.3 deg");
  else if (s.contains("fastest_accurate_pcl"))
    notes.push_back("no PCL run met 3 cm / 0.3 deg");
  for (std::size_t i = 0; i < notes.size(); ++i) std::cout << (i == 0 ? "  tilam-gicp: " : "; ") << notes[i];
  if (!notes.empty()) std::cout << "\n";
  return out;
}

// Time against input size: random subsets of KITTI frames 0-2 merged at their ground-truth poses, the source a
// second subset moved by a known transform.
json runScaling(const Options& o) {
  auto pairs = loadRegistrationCases(o.data_dir, {"kitti-0-1", "kitti-1-2"});
  if (!pairs) return {{"error", pairs.message()}};
  PointCloud pool = (*pairs)[0].target;
  for (const Eigen::Vector3d& p : (*pairs)[0].source.points) pool.points.push_back((*pairs)[0].T_reference * p);
  const Eigen::Isometry3d T_0_2 = (*pairs)[0].T_reference * (*pairs)[1].T_reference;
  for (const Eigen::Vector3d& p : (*pairs)[1].source.points) pool.points.push_back(T_0_2 * p);
  pool.intensity.clear();
  pool.line.clear();
  pool.label.clear();

  const Eigen::Isometry3d T_known = makeTransform({0.4, -0.2, 0.05}, {2.0 * M_PI / 180.0, 0.3 * M_PI / 180.0, 0.0});
  std::mt19937_64 rng(20261213);
  std::cout << "\nscaling: random subsets of KITTI 00 frames 0-2 merged (" << pool.size()
            << " points), source = another subset moved by a known transform\n";
  json rows = json::array();
  const RegistrationSettings settings;
  for (std::size_t n : {10000u, 30000u, 100000u, 300000u}) {
    if (n > pool.size()) break;
    std::vector<std::size_t> index(pool.size());
    for (std::size_t i = 0; i < index.size(); ++i) index[i] = i;
    std::shuffle(index.begin(), index.end(), rng);
    RegistrationCase c;
    c.name = "scaling-" + std::to_string(n);
    for (std::size_t i = 0; i < n; ++i) c.target.points.push_back(pool.points[index[i]]);
    for (std::size_t i = 0; i < n; ++i)
      c.source.points.push_back(T_known.inverse() * pool.points[index[index.size() - 1 - i]]);
    c.T_reference = T_known;
    Method m{"tilam-gicp", Kind::Ours, settings, {}, "", 0.0};
    Run run = runOurs(o, m, c);
    if (!run.error.empty()) {
      rows.push_back({{"points", n}, {"error", run.error}});
      continue;
    }
    const double med = summarizeTimes(run.seconds).median_s;
    const PoseError e = poseError(c.T_reference, run.T);
    std::cout << "  " << std::setw(7) << n << " points: " << fixed(med * 1e3, 1) << " ms (" << run.source_points
              << " after reduction), error " << fixed(e.translation_m * 100.0, 2) << " cm, " << fixed(e.rotation_deg, 3)
              << " deg\n";
    rows.push_back({{"points", n},
                    {"reduced_source_points", run.source_points},
                    {"median_s", med},
                    {"runs", run.seconds.size()},
                    {"per_n_log_n_ns", med / (static_cast<double>(n) * std::log2(static_cast<double>(n))) * 1e9},
                    {"error_vs_reference", poseErrorJson(e)}});
  }
  if (rows.size() >= 2 && rows.front().contains("median_s") && rows.back().contains("median_s")) {
    const double n0 = rows.front()["points"], n1 = rows.back()["points"];
    const double t0 = rows.front()["median_s"], t1 = rows.back()["median_s"];
    const double exponent = std::log(t1 / t0) / std::log(n1 / n0);
    std::cout << "  time grows as n^" << fixed(exponent, 2) << " from " << n0 << " to " << n1 << " points\n";
    return {{"sizes", rows}, {"exponent", exponent}};
  }
  return {{"sizes", rows}};
}

int runBench(const Options& o) {
  std::vector<Method> methods;
  for (const Method& m : allMethods()) {
    if (o.methods.empty() || std::find(o.methods.begin(), o.methods.end(), m.name) != o.methods.end())
      methods.push_back(m);
  }
  for (const std::string& name : o.methods) {
    if (std::none_of(methods.begin(), methods.end(), [&](const Method& m) { return m.name == name; })) {
      std::string valid;
      for (const Method& m : allMethods()) valid += " " + m.name;
      return fail("--methods: unknown method '" + name + "'; methods:" + valid);
    }
  }
  Result<std::vector<RegistrationCase>> cases = loadRegistrationCases(o.data_dir, o.cases);
  if (!cases) return fail(cases.message());

  const std::optional<std::string> python = open3dPython();
  std::cout << "tilam bench registration: " << cases->size() << " cases, " << std::thread::hardware_concurrency()
            << " cores; median of up to " << o.repeats << " runs (fewer when a method's runs exceed " << o.budget_s
            << " s); errors against each case's reference; accuracy bar 3 cm / 0.3 deg\n";
  if (!python) std::cout << "Open3D: not installed (python3 -c 'import open3d' fails); its methods are skipped\n";

  json doc = {{"bench", "registration"},
              {"hardware_concurrency", std::thread::hardware_concurrency()},
              {"repeats", o.repeats},
              {"budget_s", o.budget_s},
              {"accuracy_bar", {{"translation_m", kAccuracyTranslation_m}, {"rotation_deg", kAccuracyRotation_deg}}},
              {"open3d", python.has_value()},
              {"settings",
               {{"voxel_size_m", RegistrationSettings{}.voxel_size_m},
                {"max_correspondence_m", RegistrationSettings{}.max_correspondence_m}}}};
  json all = json::array();
  for (const RegistrationCase& c : *cases) all.push_back(runCase(o, c, methods, python));
  doc["cases"] = all;
  if (o.scaling) doc["scaling"] = runScaling(o);
  if (!o.json_out.empty()) {
    if (Status s = writeFileAtomically(o.json_out, doc.dump(2) + "\n"); !s) return fail(s.message());
    std::cout << "\nwrote " << o.json_out << "\n";
  }
  return kExitOk;
}

}  // namespace

void addRegistrationBench(CLI::App& bench, int& exit_code) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = bench.add_subcommand(
      "registration",
      "Registration speed and accuracy on real pairs (koide3, libpointmatcher car, KITTI 00 frames 0-5) and a\n"
      "simulated LMS200 turntable pair: the TILAM engine against PCL 1.13 ICP/GICP (full resolution and after a\n"
      "voxel grid) and Open3D (when python3-open3d is installed), in the same run.");
  cmd->add_option("--data", o->data_dir, testDataOptionHelp())->capture_default_str();
  cmd->add_option("--json", o->json_out, "Write every number as JSON to this file");
  cmd->add_option("--cases", o->cases, "Cases: koide3 car kitti kitti-0-1 ... kitti-4-5 sim-paper")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--methods", o->methods, "Methods to run (default: all)")->delimiter(',');
  cmd->add_option("--repeats", o->repeats, "Timed runs per method and case")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--budget", o->budget_s, "Seconds after which a method stops repeating (at least one run)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_flag("!--no-scaling", o->scaling, "Skip the time-against-size measurement");
  cmd->callback([o, &exit_code] { exit_code = runBench(*o); });
}

}  // namespace tilam::cli::bench

#include "cli/bench/peers.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/bench/timing.h"
#include "cli/console.h"
#include "cli/registration_json.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/transform_file.h"

extern char** environ;

namespace tilam::cli::bench {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

fs::path selfPath() {
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec);
}

std::string commandLine(const std::vector<std::string>& args) {
  std::string line;
  for (const std::string& a : args) line += (line.empty() ? "" : " ") + a;
  return line;
}

std::vector<char*> argvOf(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

// ---------------------------------------------------------------------------------------------------------
// tilam bench startup

constexpr double kHelpTarget_s = 0.030;       // our target for `tilam --help` as a process (README)
constexpr double kMergeSpeedupTarget = 50.0;  // `tilam merge` against PCL GICP, both as whole processes

struct StartupOptions {
  std::string data_dir = defaultTestDataDir();
  int repeats = 9;
  int pcl_repeats = 3;
  std::string json_out;
};

// Wall-clock seconds of one run of `args` with stdout and stderr sent to /dev/null, or an Error with its exit
// status.
Result<double> timeProcess(std::vector<std::string> args) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<char*> argv = argvOf(args);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int err = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) return Error(args[0] + ": cannot start: " + std::strerror(err));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return Error(args[0] + ": waitpid failed: " + std::strerror(errno));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return Error("'" + commandLine(args) + "' failed (status " + std::to_string(status) + ")");
  return seconds;
}

struct Series {
  std::string name;
  std::vector<std::string> command;
  std::vector<double> seconds;
};

json seriesJson(const Series& s) {
  const Timing t = summarizeTimes(s.seconds);
  return {{"name", s.name},           {"command", commandLine(s.command)},
          {"runs", s.seconds.size()}, {"median_s", t.median_s},
          {"min_s", t.min_s},         {"max_s", t.max_s},
          {"times_s", s.seconds}};
}

int runStartup(const StartupOptions& o) {
  const std::optional<fs::path> peers = findBenchPeers();
  if (!peers) return fail("bench startup: tilam-bench-peers (PCL's side of the comparison) is not beside tilam");
  const fs::path dir = fs::path(o.data_dir) / "koide3-gicp-pair";
  const fs::path target = dir / "251370668.pcd", source = dir / "251371071.pcd";
  Result<Eigen::Isometry3d> reference = readTransformFile(dir / "small_gicp_T_target_source.txt");
  if (!reference) return fail(missingTestData(reference.message()));
  char pattern[] = "/tmp/tilam-bench-startup-XXXXXX";
  const char* tmp_dir = mkdtemp(pattern);
  if (tmp_dir == nullptr) return fail(std::string("cannot create a temporary directory: ") + std::strerror(errno));
  const fs::path tmp(tmp_dir);
  const fs::path ours_out = tmp / "tilam_T.txt", pcl_out = tmp / "pcl_T.txt";
  const std::string self = selfPath().string();

  Series help{"tilam --help", {self, "--help"}, {}};
  Series merge{"tilam merge", {self, "merge", source.string(), target.string(), "--out", ours_out.string()}, {}};
  Series pcl{"pcl-gicp process",
             {peers->string(), "pcl-merge", target.string(), source.string(), "--out", pcl_out.string()},
             {}};
  std::cout << "tilam bench startup: whole processes, alternating, on the koide3 pair (" << target.filename().string()
            << " <- " << source.filename().string() << "); " << o.repeats << " runs of tilam, " << o.pcl_repeats
            << " of PCL GICP\n";
  std::string error;
  for (int i = 0; i < o.repeats && error.empty(); ++i) {
    for (Series* s : {&help, &merge, &pcl}) {
      if (s == &pcl && i >= o.pcl_repeats) continue;
      Result<double> t = timeProcess(s->command);
      if (!t) {
        error = t.message();
        break;
      }
      s->seconds.push_back(*t);
    }
  }
  json doc = {{"bench", "startup"}};
  if (error.empty()) {
    Result<Eigen::Isometry3d> T_ours = readTransformFile(ours_out), T_pcl = readTransformFile(pcl_out);
    if (!T_ours) error = T_ours.message();
    if (!T_pcl) error = T_pcl.message();
    if (error.empty()) {
      const double help_s = summarizeTimes(help.seconds).median_s, merge_s = summarizeTimes(merge.seconds).median_s,
                   pcl_s = summarizeTimes(pcl.seconds).median_s;
      const PoseError e_ours = poseError(*reference, *T_ours), e_pcl = poseError(*reference, *T_pcl);
      std::cout << std::fixed << std::setprecision(1) << "  tilam --help      " << help_s * 1e3 << " ms (target < "
                << kHelpTarget_s * 1e3 << " ms)\n  tilam merge       " << merge_s * 1e3 << " ms, "
                << e_ours.translation_m * 100.0 << " cm from the reference\n  PCL GICP process  " << pcl_s * 1e3
                << " ms, " << e_pcl.translation_m * 100.0 << " cm from the reference\n  tilam merge is "
                << pcl_s / merge_s << "x faster as a process (target >= " << kMergeSpeedupTarget << "x)\n";
      doc["series"] = json::array({seriesJson(help), seriesJson(merge), seriesJson(pcl)});
      doc["merge_error_vs_reference"] = poseErrorJson(e_ours);
      doc["pcl_error_vs_reference"] = poseErrorJson(e_pcl);
      doc["merge_speedup_vs_pcl_process"] = pcl_s / merge_s;
      doc["targets"] = {{"help_under_30ms", help_s < kHelpTarget_s},
                        {"merge_50x_faster_than_pcl_process", pcl_s / merge_s >= kMergeSpeedupTarget}};
    }
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!error.empty()) return fail("bench startup: " + error);
  if (!o.json_out.empty()) {
    if (Status st = writeFileAtomically(o.json_out, doc.dump(2) + "\n"); !st) return fail(st.message());
    std::cout << "wrote " << o.json_out << "\n";
  }
  return kExitOk;
}

}  // namespace

std::optional<fs::path> findBenchPeers() {
  const fs::path dir = selfPath().parent_path();
  for (const fs::path& p : {dir / "tilam-bench-peers", dir.parent_path() / "libexec" / "tilam" / "tilam-bench-peers"}) {
    if (access(p.c_str(), X_OK) == 0) return p;
  }
  return std::nullopt;
}

void addRegistrationBench(CLI::App& bench, int& exit_code) {
  CLI::App* cmd = bench.add_subcommand(
      "registration",
      "Registration speed and accuracy on real pairs and a simulated pair: the TILAM engine against PCL 1.13\n"
      "ICP/GICP and Open3D in the same run (runs tilam-bench-peers registration; see its --help)");
  cmd->set_help_flag();  // --help belongs to tilam-bench-peers registration
  cmd->allow_extras();
  cmd->prefix_command();
  cmd->callback([cmd, &exit_code] {
    const std::optional<fs::path> peers = findBenchPeers();
    if (!peers) {
      exit_code = fail("bench registration: tilam-bench-peers, which runs the PCL and Open3D peers, is not beside " +
                       selfPath().string() + " or in ../libexec/tilam");
      return;
    }
    std::vector<std::string> args = {peers->string(), "registration"};
    for (const std::string& a : cmd->remaining()) args.push_back(a);
    std::vector<char*> argv = argvOf(args);
    execv(argv[0], argv.data());
    exit_code = fail(peers->string() + ": cannot run: " + std::strerror(errno));
  });
}

void addStartupBench(CLI::App& bench, int& exit_code) {
  auto o = std::make_shared<StartupOptions>();
  CLI::App* cmd = bench.add_subcommand(
      "startup",
      "Whole-process times, alternating runs: `tilam --help`, `tilam merge` on the koide3 pair and PCL 1.13's\n"
      "GICP as a process on the same pair (tilam-bench-peers pcl-merge: PCL reads the files and registers them).\n"
      "Medians; targets: --help under 30 ms, tilam merge at least 50x faster than the PCL process.");
  cmd->add_option("--data", o->data_dir, testDataOptionHelp())->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "Runs of each tilam process")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--pcl-repeats", o->pcl_repeats, "Runs of the PCL process (about 3 s each)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--json", o->json_out, "Write every number as JSON to this file");
  cmd->callback([o, &exit_code] { exit_code = runStartup(*o); });
}

}  // namespace tilam::cli::bench

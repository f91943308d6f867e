// tilam-bench-peers: the benchmarks that need the peers' libraries (PCL, and Open3D through its Python
// package), kept out of `tilam` so that the command line starts without loading PCL and VTK. `tilam bench
// registration` runs this executable's `registration`; `tilam bench startup` runs its `pcl-merge` as the whole
// process it compares `tilam merge` with. Exit codes as tilam's: 0 success, 1 failure, 2 usage error.
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "bench_peers/pcl_peers.h"
#include "bench_peers/registration_bench.h"
#include "cli/console.h"
#include "tilam/app/version.h"
#include "tilam/core/registration/registration.h"

namespace {

struct PclMergeOptions {
  std::string target, source, out;
  std::string method = "gicp";
};

void addPclMerge(CLI::App& app, int& exit_code) {
  using namespace tilam::cli;
  auto o = std::make_shared<PclMergeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "pcl-merge",
      "PCL 1.13 as a whole registration tool: read two PCD files with PCL, register SOURCE to TARGET at full\n"
      "resolution from the identity with the TILAM engine's correspondence distance, write T_target_source");
  cmd->add_option("TARGET", o->target, "PCD file to align to")->required();
  cmd->add_option("SOURCE", o->source, "PCD file to move")->required();
  cmd->add_option("--out", o->out, "Write T_target_source here (4x4 text)")->required();
  cmd->add_option("--method", o->method, "icp or gicp")->check(CLI::IsMember({"icp", "gicp"}))->capture_default_str();
  cmd->callback([o, &exit_code] {
    tilam::cli::bench::PclRunSettings settings;
    settings.method = o->method == "icp" ? tilam::cli::bench::PclMethod::Icp : tilam::cli::bench::PclMethod::Gicp;
    settings.max_correspondence_m = tilam::RegistrationSettings{}.max_correspondence_m;
    const tilam::Status s = tilam::cli::bench::pclMergeFiles(o->target, o->source, o->out, settings);
    exit_code = s ? kExitOk : fail(s.message());
  });
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tilam::cli;
  CLI::App app{
      "tilam-bench-peers: TILAM's benchmarks against PCL and Open3D, in their own executable so that `tilam`\n"
      "itself links neither PCL nor VTK. Usually run through `tilam bench registration` and `tilam bench startup`.",
      "tilam-bench-peers"};
  app.set_version_flag("--version", std::string("tilam-bench-peers ") + TILAM_VERSION);
  app.require_subcommand(1);
  int exit_code = kExitOk;
  bench::addRegistrationBench(app, exit_code);
  addPclMerge(app, exit_code);
  return runCommandLine(app, argc, argv, exit_code);
}

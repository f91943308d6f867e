#include "cli/console.h"

#include <unistd.h>

#include <cstdio>
#include <exception>
#include <iostream>

namespace tilam::cli {

int runCommandLine(CLI::App& app, int argc, char** argv, const int& exit_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what());
  }
  return exit_code;
}

int fail(const std::string& message) {
  std::cerr << "tilam: " << message << '\n';
  return kExitFailure;
}

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), enabled_(isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && last_permille_ >= 0) std::fprintf(stderr, "\r\033[K");
}

ProgressCallback ProgressBar::callback() {
  return [this](double fraction, std::string_view step) {
    if (!enabled_) return true;
    const int permille = static_cast<int>(fraction * 1000.0);
    if (permille == last_permille_) return true;
    last_permille_ = permille;
    constexpr int kWidth = 30;
    const int filled = permille * kWidth / 1000;
    std::fprintf(stderr, "\r\033[K%s [%.*s%*s] %3d%% %.*s", label_.c_str(), filled, "##############################",
                 kWidth - filled, "", permille / 10, static_cast<int>(step.size()), step.data());
    std::fflush(stderr);
    return true;
  };
}

}  // namespace tilam::cli

#include "cli/console.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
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

std::string defaultTestDataDir() {
  const char* env = std::getenv("TILAM_TEST_DATA_DIR");
  return env != nullptr && *env != '\0' ? env : "../shared/data";
}

std::string testDataOptionHelp() {
  return "The real third-party data (README \"Test data\"); default: $TILAM_TEST_DATA_DIR, else ../shared/data\n"
         "relative to the working directory (run from a TILAM checkout's root). packaging/get-test-data.sh\n"
         "fetches it";
}

std::string missingTestData(const std::string& message) {
  return message + " (--data names the directory of the real test data; packaging/get-test-data.sh fetches it)";
}

int fail(const std::string& message) {
  std::cerr << "tilam: " << message << '\n';
  return kExitFailure;
}

ProgressBar::ProgressBar(std::string label, bool show_eta)
    : label_(std::move(label)),
      enabled_(isatty(STDERR_FILENO) == 1),
      show_eta_(show_eta),
      start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && last_permille_ >= 0) std::fprintf(stderr, "\r\033[K");
}

ProgressCallback ProgressBar::callback() {
  return [this](double fraction, std::string_view step) {
    if (!enabled_) return true;
    const int permille = static_cast<int>(fraction * 1000.0);
    if (permille == last_permille_ && !show_eta_) return true;
    last_permille_ = permille;
    last_step_ = std::string(step);
    draw();
    return true;
  };
}

void ProgressBar::printLine(const std::string& line) {
  if (enabled_ && last_permille_ >= 0) std::fprintf(stderr, "\r\033[K");
  std::fprintf(stderr, "%s\n", line.c_str());
  if (enabled_ && last_permille_ >= 0) draw();
  std::fflush(stderr);
}

void ProgressBar::draw() {
  constexpr int kWidth = 30;
  const int permille = last_permille_;
  const int filled = permille * kWidth / 1000;
  std::string eta;
  if (show_eta_ && permille > 0) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const auto left = static_cast<long>(elapsed * (1000 - permille) / permille + 0.5);
    char buf[48];
    if (left >= 3600)
      std::snprintf(buf, sizeof buf, " %ldh%02ldm left", left / 3600, (left / 60) % 60);
    else
      std::snprintf(buf, sizeof buf, " %ldm%02lds left", left / 60, left % 60);
    eta = buf;
  }
  std::fprintf(stderr, "\r\033[K%s [%.*s%*s] %3d%%%s %s", label_.c_str(), filled, "##############################",
               kWidth - filled, "", permille / 10, eta.c_str(), last_step_.c_str());
  std::fflush(stderr);
}

}  // namespace tilam::cli

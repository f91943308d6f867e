#pragma once
// The real third-party data that tests read (README "Test data"): it is not in the repository. It lives in the
// directory TILAM_TEST_DATA_DIR names at run time, by default the one CMake configured (its TILAM_TEST_DATA_DIR
// cache variable: ../shared/data beside the source root). A test that needs a dataset starts with
// TILAM_REQUIRE_REAL_DATA("dataset-folder"): when the folder is absent the test is skipped with one line naming
// it and how to get it; when the environment variable CI is set the absence fails the test instead, so a CI run
// can never pass by skipping the real-data tests.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace tilam::test {

/// $TILAM_TEST_DATA_DIR when set and not empty, else the directory the build was configured with.
inline std::filesystem::path realDataDir() {
  const char* env = std::getenv("TILAM_TEST_DATA_DIR");
  if (env != nullptr && *env != '\0') return env;
  return TILAM_DEFAULT_TEST_DATA_DIR;
}

/// The folder of one dataset, e.g. realData("koide3-gicp-pair").
inline std::filesystem::path realData(const std::string& dataset) { return realDataDir() / dataset; }

/// True when CI is set to anything but "", "0" or "false": missing real data is then a failure.
inline bool realDataRequired() {
  const char* ci = std::getenv("CI");
  if (ci == nullptr) return false;
  const std::string v = ci;
  return !v.empty() && v != "0" && v != "false";
}

/// Empty when the dataset's folder exists; otherwise the one line that says what is missing and how to get it.
inline std::string missingRealData(const std::string& dataset) {
  const std::filesystem::path dir = realData(dataset);
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) return {};
  return "real data " + dataset + " not found in " + realDataDir().string() +
         " (set TILAM_TEST_DATA_DIR, or fetch it with packaging/get-test-data.sh)";
}

}  // namespace tilam::test

/// Skips the current test (fails it under CI) when the dataset's folder is absent. Use it in a TEST body or in
/// a fixture's SetUp, before anything reads the data.
#define TILAM_REQUIRE_REAL_DATA(dataset)                                                     \
  do {                                                                                       \
    const std::string tilam_missing_data_ = ::tilam::test::missingRealData(dataset);         \
    if (!tilam_missing_data_.empty()) {                                                      \
      if (::tilam::test::realDataRequired()) FAIL() << tilam_missing_data_ << "; CI is set"; \
      GTEST_SKIP() << tilam_missing_data_;                                                   \
    }                                                                                        \
  } while (false)

#pragma once
// Repeated wall-clock timing for the benchmarks: median, minimum and maximum of the runs.

#include <algorithm>
#include <chrono>
#include <utility>
#include <vector>

namespace tilam::cli {

/// Wall-clock seconds of repeated runs.
struct Timing {
  double median_s = 0.0, min_s = 0.0, max_s = 0.0;
};

/// The median (the upper middle one of an even count), fastest and slowest of `seconds`; all 0 when empty.
inline Timing summarizeTimes(std::vector<double> seconds) {
  if (seconds.empty()) return {};
  std::sort(seconds.begin(), seconds.end());
  return {seconds[seconds.size() / 2], seconds.front(), seconds.back()};
}

/// Runs `work` `repeats` times (>= 1) and returns the median, fastest and slowest run.
template <class Work>
Timing timeRepeated(int repeats, Work&& work) {
  std::vector<double> seconds;
  for (int i = 0; i < std::max(repeats, 1); ++i) {
    const auto start = std::chrono::steady_clock::now();
    work();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return summarizeTimes(std::move(seconds));
}

}  // namespace tilam::cli

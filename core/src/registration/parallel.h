#pragma once
// Internal: running work on an explicit number of threads, without global state.

#include <utility>

#include <tbb/task_arena.h>

namespace tilam::detail {

/// Runs f on an arena of num_threads threads, or on the calling arena when num_threads is 0.
template <class F>
void runWithThreads(int num_threads, F&& f) {
  if (num_threads <= 0) {
    std::forward<F>(f)();
    return;
  }
  tbb::task_arena arena(num_threads);
  arena.execute(std::forward<F>(f));
}

}  // namespace tilam::detail

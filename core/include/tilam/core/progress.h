#pragma once
// Progress reporting and cancellation for long work (batch ICP, map building, export, simulation).
// Defined in core, implemented by the CLI (a progress bar) and the GUI (a progress dialog).

#include <functional>
#include <string_view>

namespace tilam {

/// Called from the working thread with the fraction done in [0, 1] and a short description of the step.
/// Returns false to ask the work to stop; the work then returns an Error saying it was cancelled.
/// Implementations must be cheap and thread-safe with respect to the GUI (post, do not block).
using ProgressCallback = std::function<bool(double fraction, std::string_view step)>;

/// Calls `progress` when it is set; true (go on) when it is not.
inline bool reportProgress(const ProgressCallback& progress, double fraction, std::string_view step) {
  return !progress || progress(fraction, step);
}

}  // namespace tilam

#pragma once
// tilam-inspector --bench: measurements that need the GUI (a display), with JSON out.

#include <cstddef>
#include <string>

namespace tilam::app {

/// Writes a synthetic outdoor map of `points` points (terrain with trees, binary PCD) to a temporary file, opens
/// it the way the inspector does (read, scene built off the GUI thread, first frame, rest frame) and measures
/// each step and the longest GUI-thread slice, then the frame times at rest and while moving (octree budgets)
/// and with every point, compares the LOD frames with the every-point frames pixel by pixel (PNGs into
/// `out_dir` when it is an existing directory), and times the command-line screenshot of the map. Prints JSON
/// (and writes it to `json` when given). Returns the exit code.
int runRenderBench(std::size_t points, int width, int height, const std::string& json, const std::string& out_dir);

/// Opens `session` in the main window and runs an ICP merge, its accept and a map export, recording the longest
/// gap between ticks of a 5 ms GUI-thread timer in each phase. Prints JSON (and writes it to `json`).
int runGuiLatencyBench(const std::string& session, const std::string& json);

}  // namespace tilam::app

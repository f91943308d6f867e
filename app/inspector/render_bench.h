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

/// How responsive the main window stays: a 5 ms GUI-thread timer's ticks are recorded while (1) a synthetic
/// `points`-point map opens and is drawn, (2) the window watches a live tilam-robot --sim run (the robot binary
/// beside this one, at `robot_speed` times real time) to its end, and (3) when `session` is given, it is opened,
/// merged, accepted and exported. Each phase reports its longest gap between ticks (a GUI-thread stall), the
/// number of gaps over 50 ms and its wall time. Prints JSON (and writes it to `json`). Returns the exit code.
int runGuiLatencyBench(const std::string& session, std::size_t points, double robot_speed, const std::string& json);

}  // namespace tilam::app

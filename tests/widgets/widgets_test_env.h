#pragma once
// What the widget tests share: one QApplication per test process, and a small simulated session on disk.

#include <filesystem>
#include <memory>

#include "tilam/core/session.h"
#include "tilam/widgets/document.h"

namespace tilam::widgets_test {

/// Creates the process's QApplication (once; kept to the end of the process, as Qt wants a single instance)
/// with the VTK widget's default surface format, and an isolated QSettings location. Returns false without an
/// X display: the caller fails the test (a rendering test that does not render is no test).
bool ensureApplication();

/// The paper scenario, seed 1, with a 1 deg laser (6 scans of about 11k points), simulated once per process and
/// written to a session directory below the test output folder.
const std::filesystem::path& sessionDir();
std::shared_ptr<const Session> session();

/// session() as an open document (path "paper-1") and its runs of TILAM, ICP-SLAM and odometry with the default
/// settings, made once per process. Throws when a run fails.
const widgets::InspectorDocument& document();
const widgets::MethodRuns& runs();

}  // namespace tilam::widgets_test

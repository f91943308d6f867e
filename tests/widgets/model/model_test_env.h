#pragma once
// What the inspector model tests (and the widget tests) share: a small simulated session, on disk and open.

#include <filesystem>
#include <memory>

#include "tilam/core/session.h"
#include "tilam/inspector/document.h"

namespace tilam::inspector_test {

/// The paper scenario, seed 1, with a 1 deg laser (6 scans of about 11k points), simulated once per process and
/// written to a session directory below the test output folder.
const std::filesystem::path& sessionDir();
std::shared_ptr<const Session> session();

/// session() as an open document (path "paper-1") and its runs of TILAM, ICP-SLAM and odometry with the default
/// settings, made once per process. Throws when a run fails.
const inspector::InspectorDocument& document();
const inspector::MethodRuns& runs();

}  // namespace tilam::inspector_test

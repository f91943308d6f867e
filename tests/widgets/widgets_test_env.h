#pragma once
// What the widget tests share: one QApplication per test process, and the model tests' simulated session.

#include "model/model_test_env.h"

namespace tilam::widgets_test {

/// Creates the process's QApplication (once; kept to the end of the process, as Qt wants a single instance)
/// with the VTK widget's default surface format, and an isolated QSettings location. Returns false without an
/// X display: the caller fails the test (a rendering test that does not render is no test).
bool ensureApplication();

using inspector_test::document;
using inspector_test::runs;
using inspector_test::session;
using inspector_test::sessionDir;

}  // namespace tilam::widgets_test

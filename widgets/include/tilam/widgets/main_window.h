#pragma once
// The inspector's main window.

#include <filesystem>

#include <QMainWindow>

#include "tilam/core/result.h"

namespace tilam::widgets {

class CloudView;

/// The main window: a 3D view of the open session. GUI thread only.
class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);

  /// Opens a session directory and shows its scans in the world frame, coloured by class.
  [[nodiscard]] Status openSession(const std::filesystem::path& dir);
  CloudView* cloudView() const { return view_; }

 private:
  void chooseAndOpenSession();

  CloudView* view_ = nullptr;
};

}  // namespace tilam::widgets

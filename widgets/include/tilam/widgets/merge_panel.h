#pragma once
// The Merge dock: the buttons of the merge workflow, the scan pair to merge, and the quality of the last proposal.

#include <QWidget>

#include "tilam/inspector/inspector_model.h"

class QLabel;
class QPushButton;
class QSpinBox;

namespace tilam::widgets {

/// Buttons and the quality label of the merge workflow; it decides nothing (MergeSession::controls does) and
/// only says which button was pressed. GUI thread only.
class MergePanel : public QWidget {
  Q_OBJECT

 public:
  explicit MergePanel(QWidget* parent = nullptr);

  /// Enables the buttons as `controls` says.
  void setControls(const inspector::MergeControls& controls);
  /// The quality label's text.
  void setStatusText(const QString& text);
  QString statusText() const;
  /// The range of the scan boxes for a document of `num_scans` scans: source 1 (or 0), target the map.
  void setNumScans(int num_scans);

 signals:
  void nextRequested();
  /// Merge scan `source` into scan `target` (-1: the interactive map).
  void pairRequested(int source, int target);
  void acceptRequested();
  void rejectRequested();
  void undoRequested();

 private:
  QSpinBox* source_ = nullptr;
  QSpinBox* target_ = nullptr;
  QLabel* quality_ = nullptr;
  QPushButton* next_ = nullptr;
  QPushButton* pair_ = nullptr;
  QPushButton* accept_ = nullptr;
  QPushButton* reject_ = nullptr;
  QPushButton* undo_ = nullptr;
};

}  // namespace tilam::widgets

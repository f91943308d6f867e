#pragma once
// The merge workflow: proposals, accept (asking before forcing a rejected one), reject, undo -- through the model's
// MergeSession, the long steps on the worker.

#include "tilam/widgets/controller.h"

class QWidget;

namespace tilam::widgets {

class ParametersPanel;

/// Runs the merge session's jobs on the worker and commits their outcome to the model. The view is the window's:
/// the controller says when a proposal is pending (proposed) and when the interactive map changed (mapChanged).
/// GUI thread only.
class MergeController : public Controller {
  Q_OBJECT

 public:
  /// `dialog_parent` owns the question asked before forcing a merge the quality gate rejected.
  MergeController(inspector::InspectorModel& model, TaskRunner& tasks, const ParametersPanel& parameters,
                  QWidget* dialog_parent);

  /// Proposes the smallest unmerged scan against the interactive map (started from the TILAM run).
  void mergeNextScan();
  /// Proposes scan `source` (< 0: the next unmerged one) against scan `target` (< 0: the interactive map).
  void mergeScans(int source, int target);
  /// Commits the pending proposal; asks before forcing one the quality gate rejected, unless `force`.
  void acceptMerge(bool force = false);
  void rejectMerge();
  /// Takes back the last accepted merge (not while work runs).
  void undoMerge();

 signals:
  /// A proposal is pending: the model's view is its Merge view.
  void proposed();
  /// The interactive map changed (accepted, rejected, undone): show it.
  void mapChanged();
  /// The model's merge state changed: refresh the controls and the status text.
  void changed();

 private:
  const ParametersPanel& parameters_;
  QWidget* dialog_parent_;
};

}  // namespace tilam::widgets

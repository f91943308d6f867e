#include "tilam/widgets/merge_controller.h"

#include <utility>
#include <variant>

#include <QMessageBox>
#include <QWidget>

#include "tilam/widgets/parameters_panel.h"

namespace tilam::widgets {

using inspector::AcceptJob;
using inspector::ProposalJob;
using inspector::Refusal;

MergeController::MergeController(inspector::InspectorModel& model, TaskRunner& tasks, const ParametersPanel& parameters,
                                 QWidget* dialog_parent)
    : Controller(model, tasks, dialog_parent), parameters_(parameters), dialog_parent_(dialog_parent) {}

void MergeController::mergeNextScan() { mergeScans(-1, -1); }

void MergeController::mergeScans(int source, int target) {
  auto prepared =
      model_.merge().prepareProposal(model_.sharedDocument(), model_.runs(), parameters_.settings(), source, target);
  if (const auto* refusal = std::get_if<Refusal>(&prepared)) return refuse(*refusal);
  ProposalJob job = std::get<ProposalJob>(std::move(prepared));
  start(tr("ICP merge"), [this, job](const ProgressCallback& progress) {
    Result<inspector::ProposalOutcome> outcome = inspector::MergeSession::runProposal(job, progress);
    return TaskRunner::Continuation([this, job, outcome = std::move(outcome)]() mutable {
      if (!outcome) return emit taskFailed(tr("Merge failed"), q(outcome.message()));
      if (std::optional<Refusal> refusal = model_.merge().setProposal(job, std::move(*outcome)))
        return refuse(*refusal);
      const MergeProposal& p = *model_.merge().pending();
      inspector::ViewRequest view = model_.view();
      view.view = inspector::ViewKind::Merge;
      view.scan = p.source_scan;
      model_.setView(view);
      emit logged(q(model_.merge().statusText()));
      emit changed();
      emit proposed();
    });
  });
}

void MergeController::acceptMerge(bool force) {
  if (!model_.merge().pending() || !model_.merge().builder()) return;
  if (model_.merge().acceptNeedsForce() && !force) {
    const auto answer = QMessageBox::question(dialog_parent_, tr("Accept a rejected merge?"),
                                              tr("The quality gate rejected this registration (%1). Accept it anyway?")
                                                  .arg(q(model_.merge().pending()->registration.rejection_reason)));
    if (answer != QMessageBox::Yes) return;
    force = true;
  }
  auto prepared = model_.merge().prepareAccept(force);
  if (const auto* refusal = std::get_if<Refusal>(&prepared)) return refuse(*refusal);
  // accept() re-deduplicates the map: in the background, so the GUI stays responsive on large maps.
  AcceptJob job = std::get<AcceptJob>(std::move(prepared));
  start(tr("Accepting the merge"), [this, job](const ProgressCallback& progress) {
    Result<MapBuilder> accepted = inspector::MergeSession::runAccept(job, progress);
    return TaskRunner::Continuation([this, job, accepted = std::move(accepted)]() mutable {
      if (!accepted) return emit errorRaised(tr("Cannot accept the merge"), q(accepted.message()));
      if (std::optional<Refusal> refusal = model_.merge().setAccepted(job, std::move(*accepted)))
        return refuse(*refusal);
      emit logged(q(model_.merge().statusText()));
      emit changed();
      emit mapChanged();
    });
  });
}

void MergeController::rejectMerge() {
  const std::optional<MergeProposal> pending = model_.merge().pending();
  if (!model_.merge().reject()) return;
  emit logged(tr("merge of scan %1 rejected").arg(pending->source_scan));
  emit changed();
  if (model_.merge().builder()) emit mapChanged();
}

void MergeController::undoMerge() {
  if (tasks_.busy() || !model_.merge().undo()) return;
  emit logged(q(model_.merge().statusText()));
  emit changed();
  emit mapChanged();
}

}  // namespace tilam::widgets

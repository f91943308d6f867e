#include "tilam/widgets/controller.h"

#include <utility>

namespace tilam::widgets {

Controller::Controller(inspector::InspectorModel& model, TaskRunner& tasks, QObject* parent)
    : QObject(parent), model_(model), tasks_(tasks) {}

bool Controller::start(const QString& title, TaskRunner::Job job) {
  if (tasks_.start(title, std::move(job))) return true;
  emit statusMessage(tr("Busy: wait for the running work or cancel it (Esc)"));
  return false;
}

void Controller::refuse(const inspector::Refusal& refusal) { emit errorRaised(q(refusal.title), q(refusal.message)); }

}  // namespace tilam::widgets

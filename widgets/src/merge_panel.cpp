#include "tilam/widgets/merge_panel.h"

#include <algorithm>

#include <QGridLayout>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>

namespace tilam::widgets {

MergePanel::MergePanel(QWidget* parent) : QWidget(parent) {
  auto* grid = new QGridLayout(this);
  next_ = new QPushButton(tr("Next scan into the map"));
  next_->setToolTip(tr("ICP of the smallest unmerged scan against the interactive map (Ctrl+M)"));
  source_ = new QSpinBox;
  target_ = new QSpinBox;
  target_->setMinimum(-1);
  target_->setSpecialValueText(tr("map"));
  pair_ = new QPushButton(tr("Merge scan into target"));
  accept_ = new QPushButton(tr("Accept"));
  reject_ = new QPushButton(tr("Reject"));
  undo_ = new QPushButton(tr("Undo last merge"));
  quality_ = new QLabel(tr("No merge pending."));
  quality_->setWordWrap(true);
  grid->addWidget(next_, 0, 0, 1, 4);
  grid->addWidget(new QLabel(tr("Scan")), 1, 0);
  grid->addWidget(source_, 1, 1);
  grid->addWidget(new QLabel(tr("into")), 1, 2);
  grid->addWidget(target_, 1, 3);
  grid->addWidget(pair_, 2, 0, 1, 4);
  grid->addWidget(quality_, 3, 0, 1, 4);
  grid->addWidget(accept_, 4, 0, 1, 2);
  grid->addWidget(reject_, 4, 2, 1, 2);
  grid->addWidget(undo_, 5, 0, 1, 4);
  grid->setRowStretch(6, 1);
  connect(next_, &QPushButton::clicked, this, &MergePanel::nextRequested);
  connect(pair_, &QPushButton::clicked, this, [this] { emit pairRequested(source_->value(), target_->value()); });
  connect(accept_, &QPushButton::clicked, this, &MergePanel::acceptRequested);
  connect(reject_, &QPushButton::clicked, this, &MergePanel::rejectRequested);
  connect(undo_, &QPushButton::clicked, this, &MergePanel::undoRequested);
}

void MergePanel::setControls(const inspector::MergeControls& controls) {
  next_->setEnabled(controls.propose);
  pair_->setEnabled(controls.propose);
  accept_->setEnabled(controls.accept);
  reject_->setEnabled(controls.reject);
  undo_->setEnabled(controls.undo);
}

void MergePanel::setStatusText(const QString& text) { quality_->setText(text); }

QString MergePanel::statusText() const { return quality_->text(); }

void MergePanel::setNumScans(int num_scans) {
  source_->setRange(0, num_scans - 1);
  target_->setRange(-1, num_scans - 1);
  target_->setValue(-1);
  source_->setValue(std::min(1, num_scans - 1));
}

}  // namespace tilam::widgets

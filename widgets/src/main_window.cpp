#include "tilam/widgets/main_window.h"

#include <QApplication>
#include <QFileDialog>
#include <QGuiApplication>
#include <QMenuBar>
#include <QMessageBox>
#include <QStatusBar>

#include "tilam/core/session.h"
#include "tilam/io/session_store.h"
#include "tilam/widgets/cloud_view.h"

namespace tilam::widgets {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), view_(new CloudView(this)) {
  setWindowTitle(QStringLiteral("TILAM Inspector"));
  setCentralWidget(view_);

  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open Session…"), this, &MainWindow::chooseAndOpenSession);
  open->setShortcut(QKeySequence::Open);
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"), qApp, &QApplication::quit);
  quit->setShortcut(QKeySequence::Quit);

  statusBar()->showMessage(tr("Open a session directory (File ▸ Open Session…)"));
}

Status MainWindow::openSession(const std::filesystem::path& dir) {
  QGuiApplication::setOverrideCursor(Qt::WaitCursor);
  Result<Session> session = readSession(dir);
  QGuiApplication::restoreOverrideCursor();
  if (!session) return session.error();

  const PointCloud map = groundTruthMap(*session);
  view_->setCloud(map, ColorMode::Label);
  setWindowTitle(QStringLiteral("TILAM Inspector — %1").arg(QString::fromStdString(dir.filename().string())));
  statusBar()->showMessage(tr("%1: %2 scans, %3 points (placed at ground-truth poses; green ground, red non-ground)")
                               .arg(QString::fromStdString(dir.string()))
                               .arg(session->scans.size())
                               .arg(map.size()));
  return Status::ok();
}

void MainWindow::chooseAndOpenSession() {
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Open Session"));
  if (dir.isEmpty()) return;
  if (Status s = openSession(dir.toStdString()); !s)
    QMessageBox::critical(this, tr("Cannot open session"), QString::fromStdString(s.message()));
}

}  // namespace tilam::widgets

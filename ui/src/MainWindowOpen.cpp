// MainWindow's background open: lobe-studio PATH shows its window at once and
// prepares the input (a generated sample, a store built from images) on a
// worker thread, with its progress in the status bar.

#include <QFileInfo>
#include <QProgressBar>
#include <QStatusBar>
#include <optional>

#include "lobe/project/Project.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {

struct MainWindow::BackgroundOpen {
  std::optional<Project> project;
  StudioDocument::PreparedInput input;
  QString error;
};

void MainWindow::openPathInBackground(const QString& path) {
  if (path.isEmpty() || opening_) return;
  if (document_->busy()) {
    openPath(path);  // says why it cannot
    return;
  }
  opening_ = true;
  if (!openProgress_) {
    openProgress_ = new QProgressBar(this);
    openProgress_->setObjectName("openProgress");
    openProgress_->setMaximumWidth(220);
    openProgress_->setFormat(tr("preparing: %p%"));
    statusBar()->addPermanentWidget(openProgress_);
  }
  openProgress_->setRange(0, 0);  // busy until the store build reports
  openProgress_->show();
  statusBar()->showMessage(tr("Preparing %1\u2026").arg(path));
  if (openThread_.joinable()) openThread_.join();
  auto cancel = std::make_shared<std::atomic<bool>>(false);
  openCancel_ = cancel;
  openThread_ = std::thread([this, path, cancel] {
    auto r = std::make_shared<BackgroundOpen>();
    // Progress in whole percent: one queued call per step, not per work unit.
    auto lastPercent = std::make_shared<std::atomic<int>>(-1);
    const auto progress = [this, cancel, lastPercent](std::size_t done, std::size_t total) {
      const int percent = total > 0 ? int(100 * done / total) : 0;
      if (lastPercent->exchange(percent) != percent)
        QMetaObject::invokeMethod(
            this,
            [this, percent] {
              if (!openProgress_) return;
              openProgress_->setRange(0, 100);
              openProgress_->setValue(percent);
            },
            Qt::QueuedConnection);
      return !*cancel;
    };
    try {
      QString spec = path;
      if (path.endsWith(".lobe", Qt::CaseInsensitive)) {
        r->project = loadProject(path.toStdString());
        spec = QString::fromStdString(r->project->input);
      }
      r->input = StudioDocument::prepareInput(spec, progress);
    } catch (const std::exception& e) {
      r->error = QString::fromUtf8(e.what());
    }
    QMetaObject::invokeMethod(
        this, [this, path, r] { finishBackgroundOpen(path, r); }, Qt::QueuedConnection);
  });
}

void MainWindow::finishBackgroundOpen(const QString& path,
                                      const std::shared_ptr<BackgroundOpen>& r) {
  opening_ = false;
  if (openProgress_) openProgress_->hide();
  statusBar()->clearMessage();
  bool ok = r->error.isEmpty();
  try {
    if (ok) {
      document_->installInput(std::move(r->input));
      if (r->project) document_->adoptProject(path, std::move(*r->project));
      if (document_->pickedTexel() < 0 && document_->width() > 0)
        document_->setPickedTexel((document_->height() / 2) * document_->width() +
                                  document_->width() / 2);
      addRecent(path);
      statusBar()->showMessage(tr("Opened %1").arg(path), 5000);
    }
  } catch (const std::exception& e) {
    ok = false;
    r->error = QString::fromUtf8(e.what());
  }
  if (!ok) {
    QString message = r->error;
    if (!message.contains(path)) message = path + ": " + message;
    showError(tr("Cannot open %1")
                  .arg(QFileInfo(path).fileName().isEmpty() ? path : QFileInfo(path).fileName()),
              message);
  }
  emit openFinished(ok);
}

}  // namespace lobe::ui

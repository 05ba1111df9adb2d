#include "fit/FitCommand.h"

#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {

FitCommand::FitCommand(StudioDocument* document, Project fitted)
    : QUndoCommand(
          QObject::tr("Fit J=%1 Np=%2").arg(fitted.settings.lobes).arg(fitted.settings.variates)),
      doc_(document),
      after_(std::move(fitted)) {
  if (doc_->hasProject()) before_ = doc_->project();
}

void FitCommand::undo() {
  doc_->restoreProject(before_);
}

void FitCommand::redo() {
  doc_->restoreProject(after_);
}

}  // namespace lobe::ui

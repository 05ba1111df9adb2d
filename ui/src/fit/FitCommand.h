#pragma once
// The undo command "Fit": a finished fit's project replaces the document's
// (undo puts the previous one back, or none).

#include <QUndoCommand>
#include <optional>

#include "lobe/project/Project.h"

namespace lobe::ui {

class StudioDocument;

class FitCommand : public QUndoCommand {
 public:
  FitCommand(StudioDocument* document, Project fitted);
  void undo() override;
  void redo() override;

 private:
  StudioDocument* doc_;
  std::optional<Project> before_;
  Project after_;
};

}  // namespace lobe::ui

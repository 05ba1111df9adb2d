#pragma once
// The undo commands of parameter edits (lobe editor, hemisphere overlay,
// "Refit from here"): the finest-level parameters of some texels before and
// after, written through StudioDocument::setTexelParams. Commands that share
// a merge session (one slider drag, one overlay drag, one run of wheel steps)
// merge into one undo step.

#include <QUndoCommand>
#include <QVector>
#include <cstdint>
#include <vector>

namespace lobe::ui {

class StudioDocument;

class SetParamsCommand : public QUndoCommand {
 public:
  // before/after: packed, texels.size() x layout().size(). session 0: never merges.
  SetParamsCommand(StudioDocument* document, QVector<int> texels, std::vector<double> before,
                   std::vector<double> after, const QString& text, std::uint64_t session = 0);

  void undo() override;
  void redo() override;
  int id() const override;
  bool mergeWith(const QUndoCommand* other) override;

  const QVector<int>& texels() const { return texels_; }

 private:
  StudioDocument* doc_;
  QVector<int> texels_;
  std::vector<double> before_, after_;
  std::uint64_t session_;
};

}  // namespace lobe::ui

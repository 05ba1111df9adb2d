#include "edit/EditCommands.h"

#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {

namespace {
constexpr int kParamsCommandId = 0x4c6f6265;  // "Lobe": the one id of mergeable edits
}

SetParamsCommand::SetParamsCommand(StudioDocument* document, QVector<int> texels,
                                   std::vector<double> before, std::vector<double> after,
                                   const QString& text, std::uint64_t session)
    : QUndoCommand(text),
      doc_(document),
      texels_(std::move(texels)),
      before_(std::move(before)),
      after_(std::move(after)),
      session_(session) {}

void SetParamsCommand::undo() {
  doc_->setTexelParams(texels_, before_);
}

void SetParamsCommand::redo() {
  doc_->setTexelParams(texels_, after_);
}

int SetParamsCommand::id() const {
  return session_ ? kParamsCommandId : -1;
}

bool SetParamsCommand::mergeWith(const QUndoCommand* other) {
  const auto* o = dynamic_cast<const SetParamsCommand*>(other);
  if (!o || o->session_ != session_ || o->texels_ != texels_) return false;
  after_ = o->after_;  // before_ stays: the state ahead of the whole drag
  return true;
}

}  // namespace lobe::ui

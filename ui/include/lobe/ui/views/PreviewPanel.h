#pragma once
// The 3D preview dock: PreviewView under a row of its settings (mesh, fitted
// render order, raw side by side, lights, tiling).

#include <QWidget>

namespace lobe::ui {

class PreviewView;
class StudioDocument;

class PreviewPanel : public QWidget {
  Q_OBJECT

 public:
  explicit PreviewPanel(StudioDocument* document, QWidget* parent = nullptr);
  // Null when the display has no OpenGL 4.3 (the panel then says so).
  PreviewView* view() const { return view_; }

 private:
  PreviewView* view_ = nullptr;
};

}  // namespace lobe::ui

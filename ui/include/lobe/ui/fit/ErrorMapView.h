#pragma once
// The live per-texel error map: E_err (Eq. 10) of every texel of the level
// being fitted, false-coloured on a log scale, with a colour bar. Wiring:
// `new ErrorMapView(document)`, dock it, and setController(panel->controller())
// so it follows the fit; after the fit it shows the finest level, and edits of
// the document's parameters (parametersChanged) update the edited texels. A
// project from elsewhere (undo, a file) marks the map stale until the next
// fit. A click on the finest level's map picks that texel in the document.

#include <QImage>
#include <QPointer>
#include <QVector>
#include <QWidget>

namespace lobe::ui {

class StudioDocument;
class FitController;

class ErrorMapView : public QWidget {
  Q_OBJECT

 public:
  explicit ErrorMapView(StudioDocument* document, QWidget* parent = nullptr);

  void setController(FitController* controller);
  // Shows `errors` (row-major w x h) of pyramid level `level`.
  void setErrors(int level, int width, int height, const QVector<float>& errors);

  int level() const { return level_; }
  int mapWidth() const { return w_; }
  int mapHeight() const { return h_; }
  const QVector<float>& errors() const { return errors_; }
  // True when the document's project changed since the map was made (undo of
  // "Fit", an opened project): the map is kept but marked.
  bool isStale() const { return stale_; }
  // The colour range of the bar, log10 E_err.
  double logMin() const { return logMin_; }
  double logMax() const { return logMax_; }
  QSize sizeHint() const override { return {320, 260}; }

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;

 private:
  void rebuildImage();
  void texelsEdited(const QVector<int>& texels);
  QRect mapRect() const;
  bool showsFinest() const;
  // Shows the project's saved map if it has one for this input.
  bool showProjectMap();

  StudioDocument* doc_;
  QPointer<FitController> controller_;
  int level_ = -1, w_ = 0, h_ = 0;
  QVector<float> errors_;
  double logMin_ = 0.0, logMax_ = 0.0;
  bool stale_ = false;
  QImage image_;
};

}  // namespace lobe::ui

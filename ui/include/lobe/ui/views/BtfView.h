#pragma once
// The BTF view: the texture at the chosen (light, view) pair, as
// measured, fitted (rho^ of Eq. (8)/(11) per texel) or their difference x N
// (the paper's Fig. 2), through the document's exposure and gamma. Two small
// hemisphere pickers choose the pair. A click picks a texel, a drag selects a
// region; the wheel zooms about the cursor with nearest-neighbour
// magnification, a middle- or right-button drag pans.

#include <Eigen/Core>
#include <QImage>
#include <QWidget>
#include <vector>

class QAbstractButton;
class QButtonGroup;
class QDoubleSpinBox;
class QLabel;
class QSlider;

namespace lobe::ui {

class DirectionPicker;
class StudioDocument;

class BtfView : public QWidget {
  Q_OBJECT

 public:
  explicit BtfView(StudioDocument* document, QWidget* parent = nullptr);

  // The displayed texture, width() x height() of the input, tone mapped.
  QImage image() const { return image_; }
  // The linear RGB shown at texel (x, y) in the current mode: rho, rho^, or
  // |rho - rho^| x N. Zero where nothing is shown (no project).
  Eigen::Vector3d shownValue(int x, int y) const;
  // False when the mode needs a project and there is none.
  bool showsImage() const;

  // The canvas the image is drawn on and the mapping between its pixels and
  // texel coordinates (texel (x, y) covers [x, x + 1) x [y, y + 1)).
  QWidget* canvas() const;
  QPointF canvasFromTexel(const QPointF& texel) const;
  QPointF texelFromCanvas(const QPointF& px) const;
  double zoom() const { return zoom_; }
  void setZoom(double zoom, const QPointF& anchorPx);
  void fitToWindow();

  DirectionPicker* lightPicker() const { return lightPicker_; }
  DirectionPicker* viewPicker() const { return viewPicker_; }

 signals:
  // One line about the texel under the cursor, for the status bar.
  void pixelInfo(const QString& text);

 private:
  friend class BtfCanvas;

  void rebuild();
  void updateFitted(const QVector<int>& texels);
  void rebuildImage();
  void syncControls();
  void canvasPress(QMouseEvent* e);
  void canvasMove(QMouseEvent* e);
  void canvasRelease(QMouseEvent* e);
  void canvasWheel(QWheelEvent* e);
  void paintCanvas(QPainter& p);
  QString describeTexel(int x, int y) const;

  StudioDocument* document_;
  QWidget* canvas_ = nullptr;
  DirectionPicker* lightPicker_ = nullptr;
  DirectionPicker* viewPicker_ = nullptr;
  QButtonGroup* modes_ = nullptr;
  QDoubleSpinBox* gain_ = nullptr;
  QDoubleSpinBox* exposure_ = nullptr;
  QSlider* exposureSlider_ = nullptr;
  QDoubleSpinBox* gamma_ = nullptr;
  QLabel* zoomLabel_ = nullptr;
  QLabel* pairLabel_ = nullptr;

  std::vector<float> raw_;     // W H x 3, the chosen pair
  std::vector<float> fitted_;  // W H x 3, empty without a project
  QImage image_;

  double zoom_ = 1.0;
  QPointF origin_;  // canvas pixel of texel (0, 0)'s corner
  bool fitPending_ = true;
  // Mouse state: a left press picks on release unless it moved (then a drag
  // selects); other buttons pan.
  QPointF pressPx_, lastPx_;
  Qt::MouseButton pressButton_ = Qt::NoButton;
  bool dragging_ = false;
  QRectF rubber_;  // texel coordinates, during a drag
};

}  // namespace lobe::ui

#pragma once
// The BTF view: the texture at the chosen (light, view) pair, as
// measured, fitted (rho^ of Eq. (8)/(11) per texel) or their difference x N
// (the paper's Fig. 2), through the document's exposure and gamma, or the
// error in false colour with its scale (absolute |rho - rho^| in the input's
// units, or relative to |rho| in percent). Beside it, the pair's error metrics
// (RMSE, relative SE, max |rho - rho^|), as tev shows for a comparison. Two small
// hemisphere pickers choose the pair. A click picks a texel, a drag selects a
// region; the wheel zooms about the cursor with nearest-neighbour
// magnification, a middle- or right-button drag pans.

#include <Eigen/Core>
#include <QImage>
#include <QWidget>
#include <vector>

class QAbstractButton;
class QButtonGroup;
class QComboBox;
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

  // The Error mode's measure at a texel: the RMS over R, G, B of rho - rho^
  // (Absolute, in the input's units), or that over the RMS of rho (Relative,
  // in percent; rho below 1e-3 of the pair's largest counts as that floor).
  enum class ErrorMeasure { Absolute, Relative };
  ErrorMeasure errorMeasure() const { return errorMeasure_; }
  void setErrorMeasure(ErrorMeasure measure);
  double errorAt(int x, int y) const;
  // The top of the Error mode's colour bar (the largest errorAt of the pair)
  // and its unit.
  double errorScale() const { return errorScale_; }
  QString errorUnit() const;
  // Where the Error mode's colour bar is drawn on the canvas.
  QRect colourBarRect() const;
  // Over every texel and channel of the chosen pair: sqrt(mean (rho - rho^)^2),
  // 100 sum (rho - rho^)^2 / sum rho^2 (Eq. (21) at this pair alone, its
  // weight cancels) and max |rho - rho^|. Zero without a project.
  struct PairMetrics {
    double rmse = 0.0, relativeSePercent = 0.0, maxAbs = 0.0;
  };
  PairMetrics pairMetrics() const { return metrics_; }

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
  void updateEveryFitted();
  void rebuildImage();
  void updateMetrics();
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
  QLabel* metricsLabel_ = nullptr;
  QComboBox* measure_ = nullptr;

  std::vector<float> raw_;     // W H x 3, the chosen pair
  std::vector<float> fitted_;  // W H x 3, empty without a project
  QImage image_;
  ErrorMeasure errorMeasure_ = ErrorMeasure::Absolute;
  double errorScale_ = 0.0;
  double relativeFloor_ = 0.0;  // the floor of |rho| of the Relative measure
  PairMetrics metrics_;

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

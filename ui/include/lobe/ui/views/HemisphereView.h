#pragma once
// One slice of the picked texel's ABRDF over a hemisphere (slice
// views): over the light hemisphere for the chosen view (role Light), or over
// the view hemisphere for the chosen light (role View). It shows the measured
// samples (as points or as Voronoi cells, i.e. each disc pixel coloured by its
// nearest measured direction), the fitted rho^ of Eq. (8)/(11) evaluated at
// every disc pixel, or the difference |rho - rho^| x N at the measured
// directions. The disc mapping is HemisphereOverlay.h's; an overlay (the lobe
// editor's centres) is drawn on top and gets the mouse first.

#include <Eigen/Core>
#include <QImage>
#include <QWidget>
#include <array>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/ui/views/HemisphereOverlay.h"

namespace lobe::ui {

class StudioDocument;

class HemisphereView : public QWidget {
  Q_OBJECT

 public:
  enum class Content { Raw, Fitted, Difference };

  HemisphereView(StudioDocument* document, HemisphereRole role, Content content,
                 QWidget* parent = nullptr);

  HemisphereRole role() const { return role_; }
  Content content() const { return content_; }

  // Not owned; null removes it. The overlay must outlive its use here.
  void setOverlay(HemisphereOverlay* overlay);
  HemisphereOverlay* overlay() const { return overlay_; }

  // Raw and difference contents: Voronoi cells instead of points.
  void setVoronoi(bool on);
  bool voronoi() const { return voronoi_; }

  HemisphereMapping mapping() const;

  // The directions this view varies (the sampling's lights, or its views),
  // and the one held fixed (the chosen view, or the chosen light).
  const std::vector<Direction>& directions() const;
  const Direction& fixedDirection() const;
  // Pair k of the sampling for direction i of this view.
  int pairOf(int i) const;
  // The measured direction nearest to w (largest cosine).
  int nearestSample(const Eigen::Vector3d& w) const;

  // True when there is something to show: an input and a picked texel, and a
  // project for the fitted and difference contents.
  bool hasData() const;
  // Linear RGB this view shows for measured direction i: rho (raw), rho^ at
  // that direction (fitted) or |rho - rho^| x N (difference).
  Eigen::Vector3d sampleValue(int i) const;
  // Linear RGB shown at any direction w: fitted evaluates rho^(w); raw and
  // difference show the nearest measured direction's value (its Voronoi cell).
  Eigen::Vector3d valueAt(const Eigen::Vector3d& w) const;
  // What paintEvent last drew (the widget's pixels), for tests and captures.
  QImage rendered() const;

  QSize sizeHint() const override { return {220, 240}; }
  QSize minimumSizeHint() const override { return {120, 140}; }
  bool hasHeightForWidth() const override { return true; }
  int heightForWidth(int w) const override { return w + kCaptionPx; }

 signals:
  // One line on what is under the cursor (direction, value), for a status bar.
  void hoverInfo(const QString& text);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  static constexpr int kCaptionPx = 20;

  void invalidate();
  void refreshTexel();
  void rebuildDisc();
  QString caption() const;
  void drawGrid(QPainter& p, const HemisphereMapping& m) const;
  void drawMarkers(QPainter& p, const HemisphereMapping& m) const;

  StudioDocument* document_;
  HemisphereRole role_;
  Content content_;
  HemisphereOverlay* overlay_ = nullptr;
  bool voronoi_ = false;

  // The picked texel's data, refreshed when the texel, pair or project change.
  int texel_ = -1;
  std::vector<float> raw_;        // K x 3, the whole ABRDF
  std::vector<double> params_;    // the shown lobes' (shownParams); empty without a project
  std::vector<int> cellOfPixel_;  // Voronoi cells of the disc image (-1 outside)
  QSize cellSize_;
  QImage disc_;  // the content at widget size; null: rebuild
  bool dirty_ = true;
  std::array<double, 3> shownTone_ = {0.0, 0.0, 0.0};  // exposure, gamma, gain drawn
};

}  // namespace lobe::ui

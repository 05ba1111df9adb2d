#pragma once
// A cartesian plot of the picked texel's ABRDF along one great circle of a
// hemisphere: the circle through the chosen light and view directions (or
// through the chosen direction and the normal when they are collinear). One
// direction (light or view, setRole) moves along the circle, the other is held
// at its chosen value. The fitted rho^ is drawn as curves (R, G, B), the
// measured samples within kToleranceDeg of the circle as dots.

#include <Eigen/Core>
#include <QWidget>
#include <vector>

#include "lobe/ui/views/HemisphereOverlay.h"

namespace lobe::ui {

class StudioDocument;

class GreatCirclePlot : public QWidget {
  Q_OBJECT

 public:
  static constexpr double kToleranceDeg = 4.0;

  GreatCirclePlot(StudioDocument* document, QWidget* parent = nullptr);

  void setRole(HemisphereRole role);
  HemisphereRole role() const { return role_; }

  // The upper half of the circle: w(t) = cos(t) a + sin(t) b, t in [0, 180]
  // degrees, a on the horizon, b.z >= 0.
  void circle(Eigen::Vector3d& a, Eigen::Vector3d& b) const;
  Eigen::Vector3d pointAt(double tDeg) const;

  struct Sample {
    double tDeg;          // where the direction projects onto the circle
    int index;            // the measured direction (light or view index)
    Eigen::Vector3d rho;  // its measured value at the picked texel
  };
  // Measured directions within kToleranceDeg of the circle, by t.
  std::vector<Sample> measuredSamples() const;
  // rho^ of the shown lobes (StudioDocument::shownParams) with the moving
  // direction at w(t); the project must be open.
  Eigen::Vector3d fittedAt(double tDeg) const;

  QSize sizeHint() const override { return {520, 220}; }
  QSize minimumSizeHint() const override { return {260, 150}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  StudioDocument* document_;
  HemisphereRole role_ = HemisphereRole::Light;
};

}  // namespace lobe::ui

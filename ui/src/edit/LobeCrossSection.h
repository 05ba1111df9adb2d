#pragma once
// A polar plot of one lobe's cross-section in the lobe editor: for each
// variate n, the factor G(w . xi_jn | lambda_jn) of Eq. (1) as w runs round the
// great circle through the centre xi_jn and the normal. The normal points up,
// the horizon is the horizontal line, and each variate is drawn in the plane of
// its own centre's azimuth (the right half towards it), so a curve peaks (at
// G = 1) at its centre's polar angle. The outer ring is the largest G drawn: 1,
// or more where a negative bandwidth (an unconstrained fit) makes G grow away
// from the centre. G is rotationally symmetric about its centre: every great
// circle through it gives the same curve.

#include <Eigen/Core>
#include <QWidget>
#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe::ui {

class LobeCrossSection : public QWidget {
  Q_OBJECT

 public:
  explicit LobeCrossSection(QWidget* parent = nullptr);

  // Lobe j of parameter vector x; j < 0 shows nothing.
  void setLobe(const ParameterLayout& layout, std::vector<double> x, int j);
  int lobe() const { return j_; }
  int variates() const { return j_ < 0 ? 0 : L_.Np; }

  // The direction at signed polar angle aDeg on the great circle through the
  // unit centre xiHat and the normal: cos a z + sin a u, u the centre's azimuth
  // on the horizon (+x at the pole); the centre is at a = its polar angle.
  static Eigen::Vector3d circlePoint(const Eigen::Vector3d& xiHat, double aDeg);
  // G(w(a) . xi_jn | lambda_jn) for variate n of the shown lobe, evaluated by
  // the model's variateExponent and productValue (LobeProduct.h).
  double value(int n, double aDeg) const;
  // The unit centre xi_jn / |xi_jn|.
  Eigen::Vector3d centre(int n) const;

  QSize sizeHint() const override { return {220, 160}; }
  QSize minimumSizeHint() const override { return {140, 110}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  ParameterLayout L_;
  std::vector<double> x_;
  int j_ = -1;
};

}  // namespace lobe::ui

#pragma once
// What a HemisphereView draws on top of its disc, and how it hands mouse input
// to it: the lobe editor (ui/edit) draws lobe centres there and drags them.
//
// The disc mapping. A direction w = (x, y, z) of the tangent frame (z up, the
// surface normal; phi measured from +x towards +y, as in lobe::Direction) maps
// to the unit disc by the theta-linear (azimuthal equidistant) projection
//   r = theta / 90 deg,   (u, v) = r (cos phi, sin phi),
// so the pole is the centre and the horizon (theta = 90 deg) the rim. On
// screen +u points right and +v points UP (the widget's y grows downwards;
// HemisphereMapping does the flip). Points outside the unit disc are below
// the horizon: toDirection() clamps them to the rim.

#include <Eigen/Core>
#include <QPointF>
#include <QRectF>
#include <algorithm>
#include <cmath>

class QPainter;
class QMouseEvent;
class QWheelEvent;

namespace lobe::ui {

// Which direction a HemisphereView varies: the light (omega_i, for the chosen
// view) or the view (omega_o, for the chosen light).
enum class HemisphereRole { Light, View };

// Direction <-> widget pixel mapping of one HemisphereView (see above).
class HemisphereMapping {
 public:
  HemisphereMapping() = default;
  // `disc` is the widget rectangle the unit disc is inscribed in.
  HemisphereMapping(const QRectF& disc, HemisphereRole role) : disc_(disc), role_(role) {}

  HemisphereRole role() const { return role_; }

  const QRectF& discRect() const { return disc_; }
  QPointF centre() const { return disc_.center(); }
  double radiusPx() const { return 0.5 * disc_.width(); }

  // The unit-disc point (u, v) of a direction (z up). Any length of w.
  static QPointF discFromDirection(const Eigen::Vector3d& w) {
    const double rho = std::hypot(w.x(), w.y());
    const double theta = std::atan2(rho, w.z());  // 0 at the pole, pi/2 at the horizon
    const double r = theta / (0.5 * kPi);
    if (rho <= 0.0) return {0.0, 0.0};
    return {r * w.x() / rho, r * w.y() / rho};
  }
  // The unit direction of a disc point; |(u, v)| > 1 is clamped to the rim.
  static Eigen::Vector3d directionFromDisc(const QPointF& uv) {
    const double r = std::hypot(uv.x(), uv.y());
    const double theta = std::min(r, 1.0) * 0.5 * kPi;
    const double phi = std::atan2(uv.y(), uv.x());
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
  }

  QPointF toPixel(const Eigen::Vector3d& w) const { return pixelFromDisc(discFromDirection(w)); }
  Eigen::Vector3d toDirection(const QPointF& px) const {
    return directionFromDisc(discFromPixel(px));
  }
  QPointF pixelFromDisc(const QPointF& uv) const {
    return {centre().x() + uv.x() * radiusPx(), centre().y() - uv.y() * radiusPx()};
  }
  QPointF discFromPixel(const QPointF& px) const {
    return {(px.x() - centre().x()) / radiusPx(), (centre().y() - px.y()) / radiusPx()};
  }
  // True if the pixel lies on the disc (theta <= 90 deg).
  bool contains(const QPointF& px) const {
    const QPointF uv = discFromPixel(px);
    return uv.x() * uv.x() + uv.y() * uv.y() <= 1.0;
  }

 private:
  static constexpr double kPi = 3.14159265358979323846;
  QRectF disc_;
  HemisphereRole role_ = HemisphereRole::Light;
};

// Drawn after the view's own content, in widget pixels. Mouse handlers
// return true to consume the event (the view then neither picks a direction
// nor shows a tooltip). The view calls update() on itself after a consumed
// event; an overlay whose state changes otherwise calls
// HemisphereView::update() through the view it was given to.
class HemisphereOverlay {
 public:
  virtual ~HemisphereOverlay() = default;
  virtual void paint(QPainter& painter, const HemisphereMapping& mapping) = 0;
  virtual bool mousePress(QMouseEvent*, const HemisphereMapping&) { return false; }
  virtual bool mouseMove(QMouseEvent*, const HemisphereMapping&) { return false; }
  virtual bool mouseRelease(QMouseEvent*, const HemisphereMapping&) { return false; }
  virtual bool wheel(QWheelEvent*, const HemisphereMapping&) { return false; }
};

}  // namespace lobe::ui

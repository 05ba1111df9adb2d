#include "edit/LobeCrossSection.h"

#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "lobe/model/LobeProduct.h"

namespace lobe::ui {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// One colour per variate (n = 1, 2, 3, then round again).
QColor variateColour(int n) {
  static const QColor colours[] = {QColor(255, 170, 60), QColor(90, 200, 250),
                                   QColor(150, 230, 120), QColor(230, 120, 220)};
  return colours[n % 4];
}

}  // namespace

LobeCrossSection::LobeCrossSection(QWidget* parent) : QWidget(parent) {
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
}

void LobeCrossSection::setLobe(const ParameterLayout& layout, std::vector<double> x, int j) {
  L_ = layout;
  x_ = std::move(x);
  j_ = (j >= 0 && j < L_.J && x_.size() == std::size_t(L_.size())) ? j : -1;
  update();
}

Eigen::Vector3d LobeCrossSection::circlePoint(const Eigen::Vector3d& xiHat, double aDeg) {
  const Eigen::Vector2d h(xiHat.x(), xiHat.y());
  const Eigen::Vector2d u =
      h.norm() > 1e-12 ? Eigen::Vector2d(h.normalized()) : Eigen::Vector2d(1, 0);
  const double a = aDeg * kDeg;
  return {std::sin(a) * u.x(), std::sin(a) * u.y(), std::cos(a)};
}

Eigen::Vector3d LobeCrossSection::centre(int n) const {
  return model::UnitCentres(L_, x_.data()).hat(j_, n);
}

double LobeCrossSection::value(int n, double aDeg) const {
  const Eigen::Vector3d xi = centre(n);
  // Eq. (1) for one variate, as the model evaluates it.
  return model::productValue(
      model::variateExponent(x_[std::size_t(L_.lambda(j_, n))], circlePoint(xi, aDeg), xi));
}

void LobeCrossSection::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  p.fillRect(rect(), palette().color(QPalette::Base));
  const QColor text = palette().color(QPalette::Text);
  const int line = fontMetrics().height();
  p.setPen(text);
  p.drawText(QRectF(4, 2, width() - 8, line),
             j_ < 0 ? tr("Cross-section: pick a lobe")
                    : tr("Cross-section of lobe %1: G(w \u00b7 \u03be | \u03bb) along the great "
                         "circle through each centre and the normal")
                          .arg(j_ + 1));
  if (j_ < 0) return;
  // The plot: a disc of radius R (G = 1) about the normal's foot.
  const double legendH = line * 1.2;
  const QRectF area(4, line + 6, width() - 8, height() - line - 10 - legendH);
  // The outer ring is the largest G drawn: 1 (the centre's value) unless a
  // negative bandwidth (an unconstrained fit) makes G grow away from the centre.
  double gMax = 1.0;
  for (int n = 0; n < L_.Np; ++n)
    for (int a = -180; a <= 180; ++a) gMax = std::max(gMax, value(n, a));
  const double R = std::max(10.0, std::min(area.width(), area.height()) / 2.0 - 4.0);
  const QPointF o = area.center();
  const auto at = [&](double aDeg, double g) {
    const double r = g / gMax;
    return QPointF(o.x() + r * R * std::sin(aDeg * kDeg), o.y() - r * R * std::cos(aDeg * kDeg));
  };
  // Below the horizon in a darker tone; rings at G = 0.5 and 1, the normal and the horizon.
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(24, 24, 28));
  p.drawEllipse(o, R, R);
  p.setBrush(QColor(12, 12, 14));
  p.drawPie(QRectF(o.x() - R, o.y() - R, 2 * R, 2 * R), 180 * 16, 180 * 16);
  p.setBrush(Qt::NoBrush);
  p.setPen(QPen(QColor(255, 255, 255, 60), 1.0, Qt::DotLine));
  p.drawEllipse(o, R / gMax, R / gMax);  // G = 1
  p.drawEllipse(o, 0.5 * R / gMax, 0.5 * R / gMax);
  p.setPen(QPen(QColor(200, 200, 200, 140), 1.0));
  p.drawEllipse(o, R, R);
  p.drawLine(at(-90, 1.0), at(90, 1.0));
  p.drawLine(o, at(0, 1.0));
  QFont small = p.font();
  small.setPointSizeF(std::max(6.0, small.pointSizeF() * 0.75));
  p.setFont(small);
  p.setPen(QColor(200, 200, 200, 170));
  p.drawText(at(0, 1.0) + QPointF(3, 10), "n");
  p.drawText(at(3, 0.5) + QPointF(2, 0), "0.5");
  if (gMax > 1.0) p.drawText(at(3, gMax) + QPointF(2, 10), QString::number(gMax, 'g', 3));
  // One closed curve per variate, 1 degree apart, and its key under the plot.
  QStringList keys;
  for (int n = 0; n < L_.Np; ++n) {
    QPainterPath path;
    for (int a = -180; a <= 180; ++a) {
      const QPointF q = at(a, value(n, a));
      a == -180 ? path.moveTo(q) : path.lineTo(q);
    }
    p.setPen(QPen(variateColour(n), 1.6));
    p.drawPath(path);
    keys << QString("n=%1: \u03b8 %2\u00b0 \u03bb %3")
                .arg(n + 1)
                .arg(std::acos(std::clamp(centre(n).z(), -1.0, 1.0)) / kDeg, 0, 'f', 0)
                .arg(x_[std::size_t(L_.lambda(j_, n))], 0, 'g', 3);
  }
  p.setFont(font());
  double x = 6;
  for (int n = 0; n < L_.Np; ++n) {
    p.setPen(variateColour(n));
    p.drawText(QPointF(x, height() - 4), keys[n]);
    x += fontMetrics().horizontalAdvance(keys[n]) + 12;
  }
}

}  // namespace lobe::ui

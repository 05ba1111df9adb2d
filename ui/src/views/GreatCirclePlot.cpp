#include "lobe/ui/views/GreatCirclePlot.h"

#include <Eigen/Geometry>
#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "lobe/model/SrbfReference.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/HatText.h"

namespace lobe::ui {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const Direction& chosenLight(const StudioDocument& d) {
  return d.sampling().lights()[std::size_t(d.lightIndex())];
}
const Direction& chosenView(const StudioDocument& d) {
  return d.sampling().views()[std::size_t(d.viewIndex())];
}

// A "nice" tick step (1, 2 or 5 times a power of ten) for about n ticks.
double niceStep(double range, int n) {
  const double raw = range / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10.0 * p;
}

}  // namespace

GreatCirclePlot::GreatCirclePlot(StudioDocument* document, QWidget* parent)
    : QWidget(parent), document_(document) {
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  for (auto signal : {&StudioDocument::inputChanged, &StudioDocument::projectChanged,
                      &StudioDocument::displayChanged})
    connect(document_, signal, this, [this] { update(); });
  connect(document_, &StudioDocument::pickedTexelChanged, this, [this] { update(); });
  connect(document_, &StudioDocument::pairChanged, this, [this] { update(); });
  connect(document_, &StudioDocument::parametersChanged, this, [this] { update(); });
  connect(document_, &StudioDocument::lobeVisibilityChanged, this, [this] { update(); });
}

void GreatCirclePlot::setRole(HemisphereRole role) {
  role_ = role;
  update();
}

void GreatCirclePlot::circle(Eigen::Vector3d& a, Eigen::Vector3d& b) const {
  const Eigen::Vector3d l = chosenLight(*document_).w, v = chosenView(*document_).w;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d moving = role_ == HemisphereRole::Light ? l : v;
  // The plane's normal n; 1e-6 on |n| means the two directions are equal or
  // opposite to about 0.06 degrees: no circle through both is defined then.
  Eigen::Vector3d n = l.cross(v);
  if (n.norm() < 1e-6 || std::abs(n.normalized().z()) > 1.0 - 1e-9) n = moving.cross(z);
  if (n.norm() < 1e-6) n = Eigen::Vector3d::UnitY();  // at the pole: the phi = 0 plane
  n.normalize();
  a = n.cross(z).normalized();  // on the horizon
  b = n.cross(a).normalized();
  if (b.z() < 0) b = -b;
  // t runs towards the moving direction's azimuth side last: start on the side
  // opposite to it, so the plot reads like an incidence-plane cut.
  if (a.dot(moving) > 0) a = -a;
}

Eigen::Vector3d GreatCirclePlot::pointAt(double tDeg) const {
  Eigen::Vector3d a, b;
  circle(a, b);
  return std::cos(tDeg * kDeg) * a + std::sin(tDeg * kDeg) * b;
}

std::vector<GreatCirclePlot::Sample> GreatCirclePlot::measuredSamples() const {
  std::vector<Sample> out;
  const int texel = document_->pickedTexel();
  if (!document_->hasInput() || texel < 0) return out;
  Eigen::Vector3d a, b;
  circle(a, b);
  const Eigen::Vector3d n = a.cross(b).normalized();
  const Sampling& S = document_->sampling();
  const std::vector<float> rho = document_->rawAbrdf(texel);
  const auto& dirs = role_ == HemisphereRole::Light ? S.lights() : S.views();
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Eigen::Vector3d& w = dirs[i].w;
    // Angular distance from the circle is asin |w . n|.
    if (std::asin(std::min(1.0, std::abs(w.dot(n)))) > kToleranceDeg * kDeg) continue;
    const double t = std::atan2(w.dot(b), w.dot(a)) / kDeg;
    const int k = role_ == HemisphereRole::Light ? S.pairIndex(int(i), document_->viewIndex())
                                                 : S.pairIndex(document_->lightIndex(), int(i));
    out.push_back({std::clamp(t, 0.0, 180.0), int(i),
                   Eigen::Vector3d(rho[std::size_t(k) * 3], rho[std::size_t(k) * 3 + 1],
                                   rho[std::size_t(k) * 3 + 2])});
  }
  std::sort(out.begin(), out.end(),
            [](const Sample& x, const Sample& y) { return x.tDeg < y.tDeg; });
  return out;
}

Eigen::Vector3d GreatCirclePlot::fittedAt(double tDeg) const {
  const std::vector<double> x = document_->shownParams(document_->pickedTexel());
  const Eigen::Vector3d w = pointAt(tDeg);
  if (role_ == HemisphereRole::Light)
    return model::evaluate(document_->layout(), x.data(), w, chosenView(*document_).w);
  return model::evaluate(document_->layout(), x.data(), chosenLight(*document_).w, w);
}

void GreatCirclePlot::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  p.fillRect(rect(), palette().color(QPalette::Base));
  const QColor text = palette().color(QPalette::Text);
  const QString varied = role_ == HemisphereRole::Light ? tr("light") : tr("view");
  const QString title =
      tr("Great circle through \u03c9\u1d62 and \u03c9\u2092, %1 moving").arg(varied);
  const bool fitted = document_->hasProject();
  const QString legend =
      (fitted ? tr("lines: fitted \u03c1\u0302 (R, G, B)   dots: measured \u03c1 within %1\u00b0")
              : tr("dots: measured \u03c1 within %1\u00b0 (no fitted project)"))
          .arg(kToleranceDeg);
  // The legend beside the title where both fit, else on a line of its own.
  const QFontMetricsF fm(p.font());
  const bool twoRows = fm.horizontalAdvance(title) + hatTextWidth(fm, legend) + 32 > width();
  const double top = twoRows ? 42 : 24;
  const QRectF plot(58, top, width() - 58 - 12, height() - top - 40);
  p.setPen(text);
  p.drawText(QRectF(8, 2, width() - 16, 20), Qt::AlignLeft | Qt::AlignVCenter, title);
  const int texel = document_->pickedTexel();
  if (!document_->hasInput() || texel < 0 || plot.width() < 40 || plot.height() < 30) {
    p.setPen(QColor(160, 160, 160));
    p.drawText(rect(), Qt::AlignCenter, tr("Pick a texel to plot its ABRDF"));
    return;
  }
  const std::vector<Sample> samples = measuredSamples();
  constexpr int kCurvePoints = 181;
  std::vector<Eigen::Vector3d> curve;
  if (fitted)
    for (int i = 0; i < kCurvePoints; ++i)
      curve.push_back(fittedAt(180.0 * i / (kCurvePoints - 1)));
  double yMax = 1e-6;
  for (const Sample& s : samples) yMax = std::max(yMax, s.rho.maxCoeff());
  for (const Eigen::Vector3d& c : curve) yMax = std::max(yMax, c.maxCoeff());
  yMax *= 1.08;
  const auto toPx = [&](double t, double y) {
    return QPointF(plot.left() + t / 180.0 * plot.width(),
                   plot.bottom() - std::clamp(y / yMax, -0.05, 1.05) * plot.height());
  };
  // Axes and ticks.
  p.setPen(QPen(QColor(128, 128, 128, 90), 1.0));
  const double yStep = niceStep(yMax, 4);
  QFont small = p.font();
  small.setPointSizeF(std::max(6.0, small.pointSizeF() * 0.85));
  p.setFont(small);
  for (double y = 0; y <= yMax; y += yStep) {
    p.setPen(QPen(QColor(128, 128, 128, 70), 1.0));
    p.drawLine(toPx(0, y), toPx(180, y));
    p.setPen(text);
    p.drawText(QRectF(0, toPx(0, y).y() - 8, plot.left() - 6, 16),
               Qt::AlignRight | Qt::AlignVCenter, QString::number(y, 'g', 3));
  }
  for (int t = 0; t <= 180; t += 30) {
    p.setPen(QPen(QColor(128, 128, 128, 70), 1.0));
    p.drawLine(toPx(t, 0), QPointF(toPx(t, 0).x(), plot.top()));
    p.setPen(text);
    p.drawText(QRectF(toPx(t, 0).x() - 20, plot.bottom() + 2, 40, 14), Qt::AlignCenter,
               QString::number(t));
  }
  p.drawText(QRectF(plot.left(), plot.bottom() + 16, plot.width(), 16), Qt::AlignCenter,
             tr("position along the circle (degrees from the horizon)"));
  p.save();
  p.translate(12, plot.center().y());
  p.rotate(-90);
  p.drawText(QRectF(-plot.height() / 2, -10, plot.height(), 16), Qt::AlignCenter,
             tr("\u03c1 (linear)"));
  p.restore();
  p.setPen(QPen(text, 1.0));
  p.drawRect(plot);

  // Where the chosen light and view lie on the circle (when they do).
  Eigen::Vector3d a, b;
  circle(a, b);
  const Eigen::Vector3d n = a.cross(b).normalized();
  const auto mark = [&](const Eigen::Vector3d& w, const QColor& c, const QString& label) {
    if (std::abs(w.dot(n)) > std::sin(kToleranceDeg * kDeg)) return;
    const double t = std::clamp(std::atan2(w.dot(b), w.dot(a)) / kDeg, 0.0, 180.0);
    p.setPen(QPen(c, 1.2, Qt::DashLine));
    p.drawLine(toPx(t, 0), QPointF(toPx(t, 0).x(), plot.top()));
    p.drawText(QPointF(toPx(t, 0).x() + 3, plot.top() + 12), label);
  };
  mark(chosenLight(*document_).w, QColor(255, 214, 10), tr("\u03c9\u1d62"));
  mark(chosenView(*document_).w, QColor(90, 200, 250), tr("\u03c9\u2092"));

  const QColor channel[3] = {QColor(235, 80, 80), QColor(90, 200, 90), QColor(90, 140, 255)};
  p.setClipRect(plot.adjusted(-4, -4, 4, 4));
  for (int c = 0; c < 3 && fitted; ++c) {
    QPainterPath path;
    for (int i = 0; i < kCurvePoints; ++i) {
      const QPointF q = toPx(180.0 * i / (kCurvePoints - 1), curve[std::size_t(i)][c]);
      if (i == 0)
        path.moveTo(q);
      else
        path.lineTo(q);
    }
    p.setPen(QPen(channel[c], 1.6));
    p.setBrush(Qt::NoBrush);
    p.drawPath(path);
  }
  for (int c = 0; c < 3; ++c) {
    p.setPen(QPen(channel[c].darker(150), 1.0));
    p.setBrush(channel[c]);
    for (const Sample& s : samples) p.drawEllipse(toPx(s.tDeg, s.rho[c]), 3.0, 3.0);
  }
  p.setClipping(false);
  // Legend.
  p.setPen(text);
  drawTextWithHats(p, QRectF(plot.left(), twoRows ? 20 : 2, plot.width(), 20), legend,
                   /*alignRight=*/true);
}

}  // namespace lobe::ui

#include "lobe/ui/views/DirectionPicker.h"

#include <QMouseEvent>
#include <QPainter>

#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {
namespace {
constexpr int kCaptionPx = 18;
}

DirectionPicker::DirectionPicker(StudioDocument* document, HemisphereRole role, QWidget* parent)
    : QWidget(parent), document_(document), role_(role) {
  setMouseTracking(true);
  setToolTip(role == HemisphereRole::Light ? tr("Measured light directions: click to choose one")
                                           : tr("Measured view directions: click to choose one"));
  connect(document_, &StudioDocument::pairChanged, this, [this] { update(); });
  connect(document_, &StudioDocument::inputChanged, this, [this] { update(); });
}

HemisphereMapping DirectionPicker::mapping() const {
  const double side = std::max(10, std::min(width(), height() - kCaptionPx) - 8);
  return HemisphereMapping(
      QRectF((width() - side) / 2.0, kCaptionPx + (height() - kCaptionPx - side) / 2.0, side, side),
      role_);
}

int DirectionPicker::directionAt(const QPointF& px) const {
  if (!document_->hasInput()) return -1;
  const HemisphereMapping m = mapping();
  // A little beyond the rim still counts (the outer ring sits on it).
  const QPointF uv = m.discFromPixel(px);
  if (uv.x() * uv.x() + uv.y() * uv.y() > 1.1 * 1.1) return -1;
  const Eigen::Vector3d w = m.toDirection(px);
  const Sampling& S = document_->sampling();
  const auto& dirs = role_ == HemisphereRole::Light ? S.lights() : S.views();
  int best = -1;
  double bestCos = -2.0;
  for (std::size_t i = 0; i < dirs.size(); ++i)
    if (dirs[i].w.dot(w) > bestCos) {
      bestCos = dirs[i].w.dot(w);
      best = int(i);
    }
  return best;
}

void DirectionPicker::pick(const QPointF& px) {
  const int i = directionAt(px);
  if (i < 0) return;
  if (role_ == HemisphereRole::Light)
    document_->setPair(i, document_->viewIndex());
  else
    document_->setPair(document_->lightIndex(), i);
}

void DirectionPicker::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  const HemisphereMapping m = mapping();
  const bool light = role_ == HemisphereRole::Light;
  QString caption = light ? tr("Light \u03c9\u1d62") : tr("View \u03c9\u2092");
  if (document_->hasInput()) {
    const Sampling& S = document_->sampling();
    const Direction& d = light ? S.lights()[std::size_t(document_->lightIndex())]
                               : S.views()[std::size_t(document_->viewIndex())];
    caption += QString("  %1\u00b0, %2\u00b0").arg(d.thetaDeg, 0, 'f', 0).arg(d.phiDeg, 0, 'f', 0);
  }
  p.setPen(palette().color(QPalette::WindowText));
  p.drawText(QRect(0, 0, width(), kCaptionPx), Qt::AlignCenter, caption);
  p.setPen(QPen(QColor(150, 150, 150), 1.0));
  p.setBrush(QColor(30, 30, 34));
  p.drawEllipse(m.centre(), m.radiusPx(), m.radiusPx());
  p.setPen(QPen(QColor(255, 255, 255, 40), 1.0, Qt::DotLine));
  p.setBrush(Qt::NoBrush);
  for (double f : {1.0 / 3.0, 2.0 / 3.0})
    p.drawEllipse(m.centre(), f * m.radiusPx(), f * m.radiusPx());
  if (!document_->hasInput()) return;
  const Sampling& S = document_->sampling();
  const auto& dirs = light ? S.lights() : S.views();
  const int chosen = light ? document_->lightIndex() : document_->viewIndex();
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(170, 170, 170));
  for (const Direction& d : dirs) p.drawEllipse(m.toPixel(d.w), 1.6, 1.6);
  const QColor accent = light ? QColor(255, 214, 10) : QColor(90, 200, 250);
  p.setBrush(accent);
  p.drawEllipse(m.toPixel(dirs[std::size_t(chosen)].w), 4.0, 4.0);
}

void DirectionPicker::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::LeftButton) pick(e->position());
}

void DirectionPicker::mouseMoveEvent(QMouseEvent* e) {
  if (e->buttons() & Qt::LeftButton) pick(e->position());
}

}  // namespace lobe::ui

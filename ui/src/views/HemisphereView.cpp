#include "lobe/ui/views/HemisphereView.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <array>
#include <cmath>
#include <numbers>

#include "lobe/model/SrbfReference.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/HatText.h"
#include "lobe/ui/views/ToneMap.h"

namespace lobe::ui {

HemisphereView::HemisphereView(StudioDocument* document, HemisphereRole role, Content content,
                               QWidget* parent)
    : QWidget(parent), document_(document), role_(role), content_(content) {
  setMouseTracking(true);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  const auto texelChanged = [this] {
    refreshTexel();
    invalidate();
  };
  connect(document_, &StudioDocument::inputChanged, this, texelChanged);
  connect(document_, &StudioDocument::projectChanged, this, texelChanged);
  connect(document_, &StudioDocument::pickedTexelChanged, this, texelChanged);
  connect(document_, &StudioDocument::parametersChanged, this, [this](const QVector<int>& texels) {
    if (texels.contains(texel_)) {
      refreshTexel();
      invalidate();
    }
  });
  connect(document_, &StudioDocument::lobeVisibilityChanged, this, texelChanged);
  connect(document_, &StudioDocument::pairChanged, this, [this] { invalidate(); });
  // The display mode is the BTF view's: only the tone curve and the gain
  // change what a disc shows (a mode switch would redraw six discs for nothing).
  connect(document_, &StudioDocument::displayChanged, this, [this] {
    const std::array<double, 3> tone = {document_->exposure(), document_->gamma(),
                                        document_->differenceGain()};
    if (tone == shownTone_) return;
    shownTone_ = tone;
    invalidate();
  });
  refreshTexel();
}

void HemisphereView::setOverlay(HemisphereOverlay* overlay) {
  overlay_ = overlay;
  update();
}

void HemisphereView::setVoronoi(bool on) {
  if (on == voronoi_) return;
  voronoi_ = on;
  invalidate();
}

HemisphereMapping HemisphereView::mapping() const {
  const double margin = 6.0;
  const double side = std::max(10.0, std::min<double>(width(), height() - kCaptionPx) - 2 * margin);
  const QRectF disc((width() - side) / 2.0, kCaptionPx + (height() - kCaptionPx - side) / 2.0, side,
                    side);
  return HemisphereMapping(disc, role_);
}

const std::vector<Direction>& HemisphereView::directions() const {
  const Sampling& S = document_->sampling();
  return role_ == HemisphereRole::Light ? S.lights() : S.views();
}

const Direction& HemisphereView::fixedDirection() const {
  const Sampling& S = document_->sampling();
  return role_ == HemisphereRole::Light ? S.views()[std::size_t(document_->viewIndex())]
                                        : S.lights()[std::size_t(document_->lightIndex())];
}

int HemisphereView::pairOf(int i) const {
  const Sampling& S = document_->sampling();
  return role_ == HemisphereRole::Light ? S.pairIndex(i, document_->viewIndex())
                                        : S.pairIndex(document_->lightIndex(), i);
}

int HemisphereView::nearestSample(const Eigen::Vector3d& w) const {
  const auto& dirs = directions();
  int best = 0;
  double bestCos = -2.0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const double c = dirs[i].w.dot(w);
    if (c > bestCos) {
      bestCos = c;
      best = int(i);
    }
  }
  return best;
}

bool HemisphereView::hasData() const {
  if (!document_->hasInput() || texel_ < 0 || raw_.empty()) return false;
  return content_ == Content::Raw || !params_.empty();
}

void HemisphereView::refreshTexel() {
  texel_ = document_->hasInput() ? document_->pickedTexel() : -1;
  if (texel_ >= document_->width() * document_->height()) texel_ = -1;
  raw_.clear();
  params_.clear();
  if (texel_ < 0) return;
  raw_ = document_->rawAbrdf(texel_);
  // The shown lobes only (solo and hide in the lobe editor).
  if (document_->hasProject()) params_ = document_->shownParams(texel_);
}

Eigen::Vector3d HemisphereView::sampleValue(int i) const {
  const int k = pairOf(i);
  const Eigen::Vector3d rho(raw_[std::size_t(k) * 3], raw_[std::size_t(k) * 3 + 1],
                            raw_[std::size_t(k) * 3 + 2]);
  if (content_ == Content::Raw) return rho;
  const Sampling& S = document_->sampling();
  const Eigen::Vector3d fitted =
      model::evaluate(document_->layout(), params_.data(), S.light(k).w, S.view(k).w);
  if (content_ == Content::Fitted) return fitted;
  return differenceShown(rho, fitted, document_->differenceGain());
}

Eigen::Vector3d HemisphereView::valueAt(const Eigen::Vector3d& w) const {
  if (content_ != Content::Fitted) return sampleValue(nearestSample(w));
  const Eigen::Vector3d& fixed = fixedDirection().w;
  const Eigen::Vector3d u = w.normalized();
  // Eq. (8)/(11): omega_i = the varied direction for the light role.
  return role_ == HemisphereRole::Light
             ? model::evaluate(document_->layout(), params_.data(), u, fixed)
             : model::evaluate(document_->layout(), params_.data(), fixed, u);
}

QImage HemisphereView::rendered() const {
  return const_cast<HemisphereView*>(this)->grab().toImage();
}

void HemisphereView::invalidate() {
  dirty_ = true;
  update();
}

void HemisphereView::rebuildDisc() {
  dirty_ = false;
  disc_ = QImage(size(), QImage::Format_ARGB32_Premultiplied);
  disc_.fill(Qt::transparent);
  if (!hasData()) return;
  const HemisphereMapping m = mapping();
  const ToneMap tone = ToneMap::of(*document_);
  const bool cells = content_ == Content::Fitted || voronoi_;
  if (!cells) return;  // points are drawn in paintEvent
  if (content_ != Content::Fitted && (cellSize_ != size() || cellOfPixel_.empty())) {
    // The nearest measured direction of every pixel centre: the Voronoi cells
    // on the sphere (geodesic distance, not distance on the disc).
    cellOfPixel_.assign(std::size_t(width()) * std::size_t(height()), -1);
    for (int y = 0; y < height(); ++y)
      for (int x = 0; x < width(); ++x) {
        const QPointF px(x + 0.5, y + 0.5);
        if (m.contains(px))
          cellOfPixel_[std::size_t(y) * width() + x] = nearestSample(m.toDirection(px));
      }
    cellSize_ = size();
  }
  std::vector<QRgb> cellColour;
  if (content_ != Content::Fitted) {
    cellColour.resize(directions().size());
    for (std::size_t i = 0; i < cellColour.size(); ++i)
      cellColour[i] = tone.rgb(sampleValue(int(i)));
  }
  for (int y = 0; y < height(); ++y) {
    auto* line = reinterpret_cast<QRgb*>(disc_.scanLine(y));
    for (int x = 0; x < width(); ++x) {
      const QPointF px(x + 0.5, y + 0.5);
      if (!m.contains(px)) continue;
      if (content_ == Content::Fitted) {
        line[x] = tone.rgb(valueAt(m.toDirection(px)));
      } else {
        const int cell = cellOfPixel_[std::size_t(y) * width() + x];
        if (cell >= 0) line[x] = cellColour[std::size_t(cell)];
      }
    }
  }
}

QString HemisphereView::caption() const {
  const QString side = role_ == HemisphereRole::Light ? "\u03c9\u1d62" : "\u03c9\u2092";
  switch (content_) {
    case Content::Raw:
      return tr("Measured \u03c1(%1)").arg(side);
    case Content::Fitted:
      return tr("Fitted \u03c1\u0302(%1)").arg(side);
    case Content::Difference:
      return tr("|\u03c1 \u2212 \u03c1\u0302| \u00d7 %1").arg(document_->differenceGain());
  }
  return {};
}

void HemisphereView::drawGrid(QPainter& p, const HemisphereMapping& m) const {
  p.setBrush(Qt::NoBrush);
  p.setPen(QPen(QColor(255, 255, 255, 50), 1.0, Qt::DotLine));
  for (double theta : {30.0, 60.0}) {
    const double r = theta / 90.0 * m.radiusPx();
    p.drawEllipse(m.centre(), r, r);
  }
  for (int k = 0; k < 4; ++k) {
    const double phi = k * std::numbers::pi / 4.0;
    const QPointF a = m.pixelFromDisc({std::cos(phi), std::sin(phi)});
    const QPointF b = m.pixelFromDisc({-std::cos(phi), -std::sin(phi)});
    p.drawLine(a, b);
  }
  p.setPen(QPen(QColor(200, 200, 200, 140), 1.0));
  p.drawEllipse(m.centre(), m.radiusPx(), m.radiusPx());
  QFont f = p.font();
  f.setPointSizeF(std::max(6.0, f.pointSizeF() * 0.75));
  p.setFont(f);
  p.setPen(QColor(200, 200, 200, 170));
  const QPointF east = m.pixelFromDisc({1.0, 0.0});
  p.drawText(QRectF(east.x() - 30, east.y() - 14, 28, 12), Qt::AlignRight, "\u03c6 0\u00b0");
  const QPointF north = m.pixelFromDisc({0.0, 1.0});
  p.drawText(QRectF(north.x() + 3, north.y() + 1, 40, 12), Qt::AlignLeft, "90\u00b0");
}

void HemisphereView::drawMarkers(QPainter& p, const HemisphereMapping& m) const {
  const Sampling& S = document_->sampling();
  // The chosen direction of this hemisphere: a ring.
  const int chosen =
      role_ == HemisphereRole::Light ? document_->lightIndex() : document_->viewIndex();
  const QPointF c = m.toPixel(directions()[std::size_t(chosen)].w);
  p.setBrush(Qt::NoBrush);
  p.setPen(QPen(QColor(255, 214, 10), 2.0));
  p.drawEllipse(c, 7.0, 7.0);
  // The fixed direction of the other hemisphere, and its mirror about the
  // normal (where a specular lobe peaks): a cross and a dashed ring.
  const Eigen::Vector3d fixed = fixedDirection().w;
  const Eigen::Vector3d mirror(-fixed.x(), -fixed.y(), fixed.z());
  const QPointF f = m.toPixel(fixed), r = m.toPixel(mirror);
  p.setPen(QPen(QColor(90, 200, 250), 2.0));
  p.drawLine(f + QPointF(-5, -5), f + QPointF(5, 5));
  p.drawLine(f + QPointF(-5, 5), f + QPointF(5, -5));
  p.setPen(QPen(QColor(90, 200, 250, 180), 1.2, Qt::DashLine));
  p.drawEllipse(r, 6.0, 6.0);
  (void)S;
}

void HemisphereView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().color(QPalette::Base));
  p.setPen(palette().color(QPalette::Text));
  drawTextWithHats(p, QRectF(4, 2, width() - 8, kCaptionPx - 2), caption());
  const HemisphereMapping m = mapping();
  p.setRenderHint(QPainter::Antialiasing, true);
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(24, 24, 28));
  p.drawEllipse(m.centre(), m.radiusPx(), m.radiusPx());
  if (!document_->hasInput() || texel_ < 0) {
    p.setPen(QColor(160, 160, 160));
    p.drawText(m.discRect(), Qt::AlignCenter | Qt::TextWordWrap,
               tr("Click a texel\nin the BTF view"));
    return;
  }
  if (!hasData()) {
    p.setPen(QColor(160, 160, 160));
    p.drawText(m.discRect(), Qt::AlignCenter | Qt::TextWordWrap, tr("No fitted project"));
    return;
  }
  if (dirty_ || disc_.size() != size()) rebuildDisc();
  p.drawImage(0, 0, disc_);
  drawGrid(p, m);
  if (content_ != Content::Fitted && !voronoi_) {
    const ToneMap tone = ToneMap::of(*document_);
    const double radius = std::clamp(m.radiusPx() * 0.045, 2.5, 7.0);
    p.setPen(QPen(QColor(0, 0, 0, 160), 0.8));
    for (std::size_t i = 0; i < directions().size(); ++i) {
      p.setBrush(QColor(tone.rgb(sampleValue(int(i)))));
      p.drawEllipse(m.toPixel(directions()[i].w), radius, radius);
    }
  }
  drawMarkers(p, m);
  if (overlay_) {
    p.save();
    // Kept to the disc and a margin for handles on the rim.
    QPainterPath clip;
    clip.addEllipse(m.centre(), m.radiusPx() + 10.0, m.radiusPx() + 10.0);
    p.setClipPath(clip);
    overlay_->paint(p, m);
    p.restore();
  }
}

void HemisphereView::mousePressEvent(QMouseEvent* e) {
  const HemisphereMapping m = mapping();
  if (overlay_ && overlay_->mousePress(e, m)) {
    update();
    return;
  }
  if (e->button() != Qt::LeftButton || !document_->hasInput() || !m.contains(e->position())) return;
  const int i = nearestSample(m.toDirection(e->position()));
  if (role_ == HemisphereRole::Light)
    document_->setPair(i, document_->viewIndex());
  else
    document_->setPair(document_->lightIndex(), i);
}

void HemisphereView::mouseMoveEvent(QMouseEvent* e) {
  const HemisphereMapping m = mapping();
  if (overlay_ && overlay_->mouseMove(e, m)) {
    update();
    return;
  }
  if (!hasData() || !m.contains(e->position())) return;
  const Eigen::Vector3d w = m.toDirection(e->position());
  const double theta = std::acos(std::clamp(w.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  double phi = std::atan2(w.y(), w.x()) * 180.0 / std::numbers::pi;
  if (phi < 0) phi += 360.0;
  const Eigen::Vector3d v = valueAt(w);
  const int i = nearestSample(w);
  const Direction& d = directions()[std::size_t(i)];
  emit hoverInfo(tr("%1: \u03b8 %2\u00b0 \u03c6 %3\u00b0 (nearest measured %4, \u03b8 %5\u00b0 "
                    "\u03c6 %6\u00b0)  "
                    "%7  R %8  G %9  B %10")
                     .arg(role_ == HemisphereRole::Light ? tr("Light") : tr("View"))
                     .arg(theta, 0, 'f', 1)
                     .arg(phi, 0, 'f', 1)
                     .arg(i)
                     .arg(d.thetaDeg, 0, 'f', 1)
                     .arg(d.phiDeg, 0, 'f', 1)
                     .arg(caption())
                     .arg(v[0], 0, 'g', 4)
                     .arg(v[1], 0, 'g', 4)
                     .arg(v[2], 0, 'g', 4));
}

void HemisphereView::mouseReleaseEvent(QMouseEvent* e) {
  if (overlay_ && overlay_->mouseRelease(e, mapping())) update();
}

void HemisphereView::wheelEvent(QWheelEvent* e) {
  if (overlay_ && overlay_->wheel(e, mapping())) {
    update();
    e->accept();
    return;
  }
  e->ignore();
}

}  // namespace lobe::ui

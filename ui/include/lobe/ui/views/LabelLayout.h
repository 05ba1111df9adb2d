#pragma once
// Where the labels of many markers go (the lobe editor's handles on the
// hemisphere discs): each label is a box beside its marker, placed so that no
// two boxes overlap and no box covers a marker, inside a disc. Markers close
// together push their labels outwards along rings of growing distance; the
// caller draws a leader line from a marker to a label that is not beside it.

#include <QPointF>
#include <QRectF>
#include <QSizeF>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace lobe::ui {

struct LabelPlacement {
  QRectF box;
  bool detached = false;  // not beside its marker: draw a leader line
  bool crowded = false;   // no free place: box is the least overlapping one
};

// anchors[i]: marker i's centre, sizes[i]: its label's size. The boxes stay
// inside the disc (centre, radius), keep `gap` pixels from each other and
// `markerRadius` + gap from every marker. Labels are placed in order (the
// first get the nearest places); candidates are tried nearest first, and at
// one distance those facing the disc's centre first. A label with no free
// place takes the candidate that overlaps least and is marked crowded (the
// caller may leave it out).
inline std::vector<LabelPlacement> layoutLabels(const std::vector<QPointF>& anchors,
                                                const std::vector<QSizeF>& sizes,
                                                const QPointF& centre, double radius,
                                                double markerRadius, double gap = 1.0) {
  constexpr int kAngles = 16, kRings = 10;
  std::vector<LabelPlacement> out;
  std::vector<QRectF> placed;
  const auto inside = [&](const QRectF& r) {
    for (const QPointF& c : {r.topLeft(), r.topRight(), r.bottomLeft(), r.bottomRight()})
      if (std::hypot(c.x() - centre.x(), c.y() - centre.y()) > radius) return false;
    return true;
  };
  // How much a box collides: area shared with placed boxes and markers (as squares).
  const auto overlap = [&](const QRectF& r) {
    const QRectF padded = r.adjusted(-gap, -gap, gap, gap);
    double a = 0.0;
    for (const QRectF& q : placed) {
      const QRectF i = padded.intersected(q);
      if (!i.isEmpty()) a += i.width() * i.height();
    }
    const double m = markerRadius + gap;
    for (const QPointF& p : anchors) {
      const QRectF i = padded.intersected(QRectF(p.x() - m, p.y() - m, 2 * m, 2 * m));
      if (!i.isEmpty()) a += i.width() * i.height();
    }
    return a;
  };
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    const QPointF a = anchors[i];
    const QSizeF s = sizes[i];
    const double inward = std::atan2(centre.y() - a.y(), centre.x() - a.x());
    QRectF best;
    double bestOverlap = -1.0;
    bool found = false, detached = false;
    for (int ring = 0; ring < kRings && !found; ++ring) {
      const double d = markerRadius + gap + ring * (s.height() + gap);
      // At this distance, the angles nearest to the inward direction first.
      std::vector<double> angles;
      for (int k = 0; k < kAngles; ++k) angles.push_back(2.0 * std::numbers::pi * k / kAngles);
      std::sort(angles.begin(), angles.end(), [&](double x, double y) {
        return std::abs(std::remainder(x - inward, 2 * std::numbers::pi)) <
               std::abs(std::remainder(y - inward, 2 * std::numbers::pi));
      });
      for (double t : angles) {
        const QPointF dir(std::cos(t), std::sin(t));
        // The box's centre, so that its edge is d from the marker along dir.
        const QPointF c =
            a + QPointF(dir.x() * (d + s.width() / 2), dir.y() * (d + s.height() / 2));
        const QRectF r(c.x() - s.width() / 2, c.y() - s.height() / 2, s.width(), s.height());
        if (!inside(r)) continue;
        const double o = overlap(r);
        if (bestOverlap < 0 || o < bestOverlap) {
          best = r;
          bestOverlap = o;
          detached = ring > 0;
        }
        if (o == 0.0) {
          found = true;
          break;
        }
      }
    }
    if (bestOverlap < 0) {  // no candidate inside the disc: beside the marker, inwards
      best = QRectF(a + QPointF(std::cos(inward), std::sin(inward)) * (markerRadius + gap), s);
      detached = false;
    }
    // A crowded label keeps no place: the labels after it may use the space.
    if (found) placed.push_back(best);
    out.push_back({best, detached, !found});
  }
  return out;
}

}  // namespace lobe::ui

#pragma once
// The false colours of error displays (the Error Map dock, the BTF view's
// Error mode): a perceptually ordered dark-blue -> yellow ramp (viridis' end
// points and three interior stops) and a vertical colour bar with its labels.

#include <QColor>
#include <QPainter>
#include <QRect>
#include <QString>
#include <algorithm>

namespace lobe::ui {

// The ramp at t in [0, 1] (clamped).
inline QColor falseColour(double t) {
  static const QColor stops[5] = {QColor(68, 1, 84), QColor(59, 82, 139), QColor(33, 145, 140),
                                  QColor(94, 201, 98), QColor(253, 231, 37)};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, int(t));
  const double f = t - i;
  const QColor& a = stops[i];
  const QColor& b = stops[i + 1];
  return QColor(int(a.red() + f * (b.red() - a.red())),
                int(a.green() + f * (b.green() - a.green())),
                int(a.blue() + f * (b.blue() - a.blue())));
}

// The ramp from the bottom (t = 0) to the top (t = 1) of `bar`, framed in the
// painter's pen, with `top` and `bottom` written to its right.
inline void drawColourBar(QPainter& p, const QRect& bar, const QString& top,
                          const QString& bottom) {
  for (int y = 0; y < bar.height(); ++y)
    p.fillRect(bar.left(), bar.bottom() - y, bar.width(), 1, falseColour(double(y) / bar.height()));
  p.drawRect(bar);
  p.drawText(bar.right() + 3, bar.top() + 10, top);
  p.drawText(bar.right() + 3, bar.bottom(), bottom);
}

}  // namespace lobe::ui

#pragma once
// Painted text with the hat of rho-hat (the fit, Eq. 8): every combining
// circumflex U+0302 is drawn as a chevron over the character before it. Qt's
// shaping with the fonts of a plain X server (DejaVu through fontconfig) draws
// nothing for the combining mark, so "fitted rho-hat" read as the measured rho.

#include <QFontMetricsF>
#include <QPainter>
#include <QString>
#include <QStringList>

namespace lobe::ui {

// The width `text` takes when drawn by drawTextWithHats (the marks take none).
inline double hatTextWidth(const QFontMetricsF& fm, const QString& text) {
  return fm.horizontalAdvance(QString(text).remove(QChar(0x0302)));
}

// Draws `text` in `r`, vertically centred, aligned left or right (`alignRight`).
inline void drawTextWithHats(QPainter& p, const QRectF& r, const QString& text,
                             bool alignRight = false) {
  const QFontMetricsF fm(p.font());
  double x = alignRight ? r.right() - hatTextWidth(fm, text) : r.left();
  const double base = r.top() + (r.height() + fm.ascent() - fm.descent()) / 2.0;
  const QStringList parts = text.split(QChar(0x0302));
  for (int i = 0; i < parts.size(); ++i) {
    const QString& s = parts[i];
    p.drawText(QPointF(x, base), s);
    const double w = fm.horizontalAdvance(s);
    if (i + 1 < parts.size() && !s.isEmpty()) {
      // The chevron spans 60 % of the letter, a third of an x-height tall, one
      // pixel above the x-height (rho has no ascender).
      const double cw = fm.horizontalAdvance(s.back());
      const double cx = x + w - cw / 2.0, y0 = base - fm.xHeight() - 1.0;
      const double h = fm.xHeight() / 3.0, half = 0.3 * cw;
      p.save();
      p.setRenderHint(QPainter::Antialiasing, true);
      p.setPen(QPen(p.pen().color(), std::max(1.0, fm.height() / 14.0)));
      p.drawLine(QPointF(cx - half, y0), QPointF(cx, y0 - h));
      p.drawLine(QPointF(cx, y0 - h), QPointF(cx + half, y0));
      p.restore();
    }
    x += w;
  }
}

}  // namespace lobe::ui

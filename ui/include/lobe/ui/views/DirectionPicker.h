#pragma once
// A small polar plot of the measured directions of one hemisphere (lights or
// views, HemisphereOverlay.h's disc mapping): a click picks the nearest one.

#include <QWidget>

#include "lobe/ui/views/HemisphereOverlay.h"

namespace lobe::ui {

class StudioDocument;

class DirectionPicker : public QWidget {
  Q_OBJECT

 public:
  DirectionPicker(StudioDocument* document, HemisphereRole role, QWidget* parent = nullptr);

  HemisphereMapping mapping() const;
  // The measured direction nearest to a widget pixel, -1 off the disc.
  int directionAt(const QPointF& px) const;

  QSize sizeHint() const override { return {132, 150}; }
  QSize minimumSizeHint() const override { return {100, 118}; }

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;

 private:
  void pick(const QPointF& px);

  StudioDocument* document_;
  HemisphereRole role_;
};

}  // namespace lobe::ui

#pragma once
// The slice views of the picked texel: the ABRDF over the light
// hemisphere for the chosen view and over the view hemisphere for the chosen
// light, each as measured | fitted | difference discs (HemisphereView), the
// great-circle plot through both directions and the texel's SE ratio.

#include <QWidget>

#include "lobe/ui/views/HemisphereView.h"

class QCheckBox;
class QComboBox;
class QLabel;

namespace lobe::ui {

class GreatCirclePlot;
class StudioDocument;

class SliceView : public QWidget {
  Q_OBJECT

 public:
  explicit SliceView(StudioDocument* document, QWidget* parent = nullptr);

  HemisphereView* hemisphere(HemisphereRole role, HemisphereView::Content content) const;
  GreatCirclePlot* plot() const { return plot_; }
  // "SE ratio 1.23 %" for the picked texel (empty text without a project).
  QLabel* seRatioLabel() const { return seRatio_; }
  void setVoronoi(bool on);

 signals:
  void hoverInfo(const QString& text);

 private:
  void refreshLabels();

  StudioDocument* document_;
  HemisphereView* views_[2][3] = {};
  GreatCirclePlot* plot_ = nullptr;
  QLabel* texelLabel_ = nullptr;
  QLabel* seRatio_ = nullptr;
  QLabel* rowLabel_[2] = {};
  QCheckBox* voronoi_ = nullptr;
  QComboBox* plotRole_ = nullptr;
};

}  // namespace lobe::ui

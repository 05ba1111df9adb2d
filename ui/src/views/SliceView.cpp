#include "lobe/ui/views/SliceView.h"

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QSplitter>
#include <QVBoxLayout>

#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/GreatCirclePlot.h"

namespace lobe::ui {

SliceView::SliceView(StudioDocument* document, QWidget* parent)
    : QWidget(parent), document_(document) {
  auto* top = new QHBoxLayout;
  texelLabel_ = new QLabel(this);
  seRatio_ = new QLabel(this);
  seRatio_->setObjectName("seRatio");
  QFont bold = seRatio_->font();
  bold.setBold(true);
  seRatio_->setFont(bold);
  voronoi_ = new QCheckBox(tr("Voronoi cells"), this);
  voronoi_->setToolTip(tr("Show each measured sample as the cell of directions nearest to it"));
  plotRole_ = new QComboBox(this);
  plotRole_->addItem(tr("Plot: light moves"));
  plotRole_->addItem(tr("Plot: view moves"));
  top->addWidget(texelLabel_);
  top->addSpacing(12);
  top->addWidget(seRatio_);
  top->addStretch(1);
  // The switches on a second row: the dock may be narrow (docs/GUI.md).
  auto* switches = new QHBoxLayout;
  switches->addWidget(voronoi_);
  switches->addWidget(plotRole_);
  switches->addStretch(1);

  auto* grid = new QGridLayout;
  grid->setSpacing(4);
  const HemisphereRole roles[2] = {HemisphereRole::Light, HemisphereRole::View};
  const HemisphereView::Content contents[3] = {HemisphereView::Content::Raw,
                                               HemisphereView::Content::Fitted,
                                               HemisphereView::Content::Difference};
  for (int r = 0; r < 2; ++r) {
    rowLabel_[r] = new QLabel(this);
    rowLabel_[r]->setWordWrap(true);
    grid->addWidget(rowLabel_[r], 2 * r, 0, 1, 3);
    for (int c = 0; c < 3; ++c) {
      views_[r][c] = new HemisphereView(document_, roles[r], contents[c], this);
      grid->addWidget(views_[r][c], 2 * r + 1, c);
      connect(views_[r][c], &HemisphereView::hoverInfo, this, &SliceView::hoverInfo);
    }
  }
  auto* discs = new QWidget(this);
  discs->setLayout(grid);
  plot_ = new GreatCirclePlot(document_, this);
  auto* split = new QSplitter(Qt::Vertical, this);
  split->addWidget(discs);
  split->addWidget(plot_);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 1);
  split->setChildrenCollapsible(false);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addLayout(top);
  layout->addLayout(switches);
  layout->addWidget(split, 1);

  connect(voronoi_, &QCheckBox::toggled, this, &SliceView::setVoronoi);
  connect(plotRole_, &QComboBox::currentIndexChanged, this,
          [this](int i) { plot_->setRole(i == 0 ? HemisphereRole::Light : HemisphereRole::View); });
  for (auto signal : {&StudioDocument::inputChanged, &StudioDocument::projectChanged})
    connect(document_, signal, this, &SliceView::refreshLabels);
  connect(document_, &StudioDocument::pickedTexelChanged, this, &SliceView::refreshLabels);
  connect(document_, &StudioDocument::pairChanged, this, &SliceView::refreshLabels);
  connect(document_, &StudioDocument::parametersChanged, this, [this](const QVector<int>& texels) {
    if (texels.contains(document_->pickedTexel())) refreshLabels();
  });
  refreshLabels();
}

HemisphereView* SliceView::hemisphere(HemisphereRole role, HemisphereView::Content content) const {
  return views_[role == HemisphereRole::Light ? 0 : 1][int(content)];
}

void SliceView::setVoronoi(bool on) {
  if (voronoi_->isChecked() != on) voronoi_->setChecked(on);
  for (auto& row : views_)
    for (HemisphereView* v : row) v->setVoronoi(on);
}

void SliceView::refreshLabels() {
  const int t = document_->pickedTexel();
  const bool picked =
      document_->hasInput() && t >= 0 && t < document_->width() * document_->height();
  if (!picked) {
    texelLabel_->setText(document_->hasInput() ? tr("No texel picked") : tr("No input open"));
    seRatio_->clear();
  } else {
    texelLabel_->setText(
        tr("Texel (%1, %2)").arg(t % document_->width()).arg(t / document_->width()));
    seRatio_->setText(document_->hasProject()
                          ? tr("SE ratio %1 %").arg(document_->texelSeRatioPercent(t), 0, 'f', 3)
                          : tr("(not fitted)"));
  }
  if (!document_->hasInput()) {
    rowLabel_[0]->setText(tr("Light hemisphere \u03c9\u1d62"));
    rowLabel_[1]->setText(tr("View hemisphere \u03c9\u2092"));
    return;
  }
  const Sampling& S = document_->sampling();
  const Direction& v = S.views()[std::size_t(document_->viewIndex())];
  const Direction& l = S.lights()[std::size_t(document_->lightIndex())];
  rowLabel_[0]->setText(
      tr("<b>Light hemisphere \u03c9\u1d62</b> for view %1 (\u03b8 %2\u00b0, \u03c6 %3\u00b0)")
          .arg(document_->viewIndex())
          .arg(v.thetaDeg, 0, 'f', 1)
          .arg(v.phiDeg, 0, 'f', 1));
  rowLabel_[1]->setText(
      tr("<b>View hemisphere \u03c9\u2092</b> for light %1 (\u03b8 %2\u00b0, \u03c6 %3\u00b0)")
          .arg(document_->lightIndex())
          .arg(l.thetaDeg, 0, 'f', 1)
          .arg(l.phiDeg, 0, 'f', 1));
}

}  // namespace lobe::ui

#include "lobe/ui/views/PreviewPanel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QSpinBox>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include "lobe/ui/views/PreviewView.h"

namespace lobe::ui {

PreviewPanel::PreviewPanel(StudioDocument* document, QWidget* parent) : QWidget(parent) {
  QString why;
  if (!PreviewView::openGlAvailable(&why)) {
    auto* message =
        new QLabel(tr("<b>No 3D preview</b><p>The preview needs OpenGL 4.3 (core profile): %1.</p>"
                      "<p>Every other view works without it, and <tt>lobe render PROJECT --scene "
                      "SCENE.json -o IMAGE</tt> renders offscreen.</p>")
                       .arg(why),
                   this);
    message->setObjectName("previewUnavailable");
    message->setWordWrap(true);
    message->setAlignment(Qt::AlignCenter);
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(message);
    return;
  }
  view_ = new PreviewView(document, this);
  auto* mesh = new QComboBox(this);
  mesh->setObjectName("previewMesh");
  mesh->addItems({tr("Plane"), tr("Sphere"), tr("Cloth")});
  mesh->setCurrentIndex(int(view_->mesh()));
  auto* mode = new QComboBox(this);
  mode->setObjectName("previewMode");
  mode->addItem(tr("Filter \u2192 reconstruct"));
  mode->addItem(tr("Reconstruct \u2192 filter"));
  mode->setCurrentIndex(int(view_->fittedMode()));
  mode->setToolTip(
      tr("Section 6.3: filter the parameters then evaluate (fast, the paper's), or "
         "evaluate at the filter's texels then blend (the reference)"));
  auto* raw = new QCheckBox(tr("Raw beside"), this);
  raw->setObjectName("previewRaw");
  raw->setChecked(view_->sideBySide());
  raw->setToolTip(
      tr("Render the measured data beside the fit (9 nearest measured pairs per light)"));
  auto* lights = new QSpinBox(this);
  lights->setRange(1, PreviewView::kMaxLights);
  lights->setValue(view_->lightCount());
  lights->setPrefix(tr("Lights "));
  auto* tiling = new QDoubleSpinBox(this);
  tiling->setRange(0.25, 32.0);
  tiling->setSingleStep(0.5);
  tiling->setValue(2.0);
  tiling->setPrefix(tr("Tiling \u00d7"));
  auto* synthesis = new QCheckBox(tr("Synthesize"), this);
  synthesis->setObjectName("previewSynthesis");
  synthesis->setChecked(view_->synthesis());
  synthesis->setToolTip(
      tr("Section 6.3: show a surface larger than the sample through a synthesized coordinate "
         "map instead of tiling it (the raw half stays tiled)"));
  auto* surface = new QSpinBox(this);
  surface->setObjectName("previewSurfaceSamples");
  surface->setRange(2, 16);
  surface->setValue(view_->surfaceSamples());
  surface->setPrefix(tr("Surface "));
  surface->setSuffix(tr(" \u00d7 samples"));
  auto* reset = new QToolButton(this);
  reset->setText(tr("Reset view"));

  // A tool bar: on a narrow dock what does not fit goes into its extension menu.
  auto* bar = new QToolBar(this);
  bar->setObjectName("previewToolBar");
  for (QWidget* w :
       std::initializer_list<QWidget*>{mesh, mode, raw, lights, tiling, synthesis, surface, reset})
    bar->addWidget(w);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addWidget(bar);
  layout->addWidget(view_, 1);

  connect(mesh, &QComboBox::currentIndexChanged, this,
          [this](int i) { view_->setMesh(PreviewView::MeshKind(i)); });
  connect(mode, &QComboBox::currentIndexChanged, this,
          [this](int i) { view_->setFittedMode(PreviewView::FittedMode(i)); });
  connect(raw, &QCheckBox::toggled, view_, &PreviewView::setSideBySide);
  connect(lights, &QSpinBox::valueChanged, view_, &PreviewView::setLightCount);
  connect(tiling, &QDoubleSpinBox::valueChanged, view_, &PreviewView::setTiling);
  connect(synthesis, &QCheckBox::toggled, view_, &PreviewView::setSynthesis);
  connect(surface, &QSpinBox::valueChanged, view_, &PreviewView::setSurfaceSamples);
  connect(reset, &QToolButton::clicked, view_, &PreviewView::resetCamera);
}

}  // namespace lobe::ui

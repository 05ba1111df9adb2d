#include "lobe/ui/views/BtfView.h"

#include <QButtonGroup>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QSlider>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "lobe/model/SrbfReference.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/DirectionPicker.h"
#include "lobe/ui/views/FalseColour.h"
#include "lobe/ui/views/ToneMap.h"

namespace lobe::ui {

// The image surface; it hands everything to its BtfView.
class BtfCanvas : public QWidget {
 public:
  explicit BtfCanvas(BtfView* view) : QWidget(view), view_(view) {
    setMouseTracking(true);
    setMinimumSize(200, 200);
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
    setCursor(Qt::CrossCursor);
  }

 protected:
  void paintEvent(QPaintEvent*) override {
    QPainter p(this);
    view_->paintCanvas(p);
  }
  void mousePressEvent(QMouseEvent* e) override { view_->canvasPress(e); }
  void mouseMoveEvent(QMouseEvent* e) override { view_->canvasMove(e); }
  void mouseReleaseEvent(QMouseEvent* e) override { view_->canvasRelease(e); }
  void wheelEvent(QWheelEvent* e) override { view_->canvasWheel(e); }
  void resizeEvent(QResizeEvent*) override {
    if (view_->fitPending_) view_->fitToWindow();
  }

 private:
  BtfView* view_;
};

namespace {

// Canvas pixels at the right kept for the Error mode's colour bar and labels.
constexpr int kColourBarRoom = 100;

QToolButton* modeButton(const QString& text, const QString& tip, QWidget* parent) {
  auto* b = new QToolButton(parent);
  b->setText(text);
  b->setToolTip(tip);
  b->setCheckable(true);
  b->setAutoRaise(false);
  b->setToolButtonStyle(Qt::ToolButtonTextOnly);
  // The checked mode in the highlight colour: Fusion's dark sunken look alone
  // is hard to tell from the others.
  b->setStyleSheet(
      "QToolButton { padding: 2px 8px; border: 1px solid #505055; border-radius: 3px; }"
      "QToolButton:checked { background-color: #2a82da; color: white; border-color: #7ab8f0; }");
  return b;
}

}  // namespace

BtfView::BtfView(StudioDocument* document, QWidget* parent) : QWidget(parent), document_(document) {
  canvas_ = new BtfCanvas(this);
  lightPicker_ = new DirectionPicker(document_, HemisphereRole::Light, this);
  viewPicker_ = new DirectionPicker(document_, HemisphereRole::View, this);

  modes_ = new QButtonGroup(this);
  modes_->setExclusive(true);
  auto* raw = modeButton(tr("Raw"), tr("The measured texture of the pair (1)"), this);
  auto* fitted = modeButton(tr("Fitted"), tr("The fitted reconstruction \u03c1\u0302 (2)"), this);
  auto* diff =
      modeButton(tr("Difference"), tr("|\u03c1 \u2212 \u03c1\u0302| times the gain (3)"), this);
  raw->setObjectName("modeRaw");
  fitted->setObjectName("modeFitted");
  auto* error = modeButton(tr("Error"), tr("The error in false colour, with its scale (4)"), this);
  diff->setObjectName("modeDifference");
  error->setObjectName("modeError");
  modes_->addButton(raw, int(DisplayMode::Raw));
  modes_->addButton(fitted, int(DisplayMode::Fitted));
  modes_->addButton(diff, int(DisplayMode::Difference));
  modes_->addButton(error, int(DisplayMode::Error));
  measure_ = new QComboBox(this);
  measure_->setObjectName("errorMeasure");
  measure_->addItem(tr("|raw \u2212 fit|"));
  measure_->addItem(tr("relative %"));
  measure_->setToolTip(
      tr("Error mode: the RMS over R, G, B of \u03c1 \u2212 \u03c1\u0302 in the input's units, "
         "or that relative to the RMS of \u03c1, in percent"));

  gain_ = new QDoubleSpinBox(this);
  gain_->setObjectName("differenceGain");
  gain_->setRange(1.0, 1024.0);
  gain_->setDecimals(0);
  gain_->setPrefix(QString::fromUtf8("\u00d7 "));
  gain_->setToolTip(tr("Difference gain N"));
  exposure_ = new QDoubleSpinBox(this);
  exposure_->setObjectName("exposure");
  exposure_->setRange(-16.0, 16.0);
  exposure_->setSingleStep(0.25);
  exposure_->setDecimals(2);
  exposure_->setSuffix(tr(" EV"));
  exposure_->setToolTip(tr("Exposure in stops: values are scaled by 2^EV"));
  exposureSlider_ = new QSlider(Qt::Horizontal, this);
  exposureSlider_->setRange(-64, 64);  // quarter stops
  exposureSlider_->setMinimumWidth(110);
  exposureSlider_->setMaximumWidth(160);
  exposureSlider_->setToolTip(tr("Exposure in quarter stops"));
  gamma_ = new QDoubleSpinBox(this);
  gamma_->setObjectName("gamma");
  gamma_->setRange(0.2, 5.0);
  gamma_->setSingleStep(0.1);
  gamma_->setDecimals(2);
  gamma_->setPrefix(tr("\u03b3 "));
  gamma_->setToolTip(tr("Display gamma: shown = (2^EV \u03c1)^(1/\u03b3)"));
  auto* fit = new QToolButton(this);
  fit->setText(tr("Fit"));
  fit->setToolTip(tr("Fit the texture to the view"));
  auto* one = new QToolButton(this);
  one->setText(tr("1:1"));
  one->setToolTip(tr("One screen pixel per texel"));
  zoomLabel_ = new QLabel(this);
  zoomLabel_->setObjectName("zoom");
  // As wide as its widest text ("10000 %"), so a zoom change never moves the buttons.
  zoomLabel_->setFixedWidth(zoomLabel_->fontMetrics().horizontalAdvance("10000.0 %") + 6);
  zoomLabel_->setAlignment(Qt::AlignRight | Qt::AlignVCenter);

  // A tool bar, not a row of widgets: on a narrow window what does not fit
  // moves into its extension menu instead of widening the window.
  auto* bar = new QToolBar(this);
  bar->setObjectName("btfToolBar");
  bar->setIconSize(QSize(16, 16));
  bar->addWidget(raw);
  bar->addWidget(fitted);
  bar->addWidget(diff);
  bar->addWidget(gain_);
  bar->addWidget(error);
  bar->addWidget(measure_);
  bar->addSeparator();
  bar->addWidget(new QLabel(tr("Exposure "), this));
  bar->addWidget(exposureSlider_);
  bar->addWidget(exposure_);
  bar->addWidget(gamma_);
  bar->addSeparator();
  bar->addWidget(zoomLabel_);
  bar->addWidget(fit);
  bar->addWidget(one);

  pairLabel_ = new QLabel(this);
  pairLabel_->setObjectName("pairLabel");
  pairLabel_->setWordWrap(true);
  pairLabel_->setAlignment(Qt::AlignHCenter | Qt::AlignTop);
  // The side column has a fixed width: a longer pair text wraps instead of
  // shifting the pickers and resizing the canvas (and with it the zoom).
  auto* sideWidget = new QWidget(this);
  sideWidget->setObjectName("pairColumn");
  sideWidget->setFixedWidth(lightPicker_->sizeHint().width() + 8);
  auto* side = new QVBoxLayout(sideWidget);
  side->setContentsMargins(0, 0, 0, 0);
  side->addWidget(lightPicker_);
  side->addWidget(viewPicker_);
  side->addWidget(pairLabel_);
  metricsLabel_ = new QLabel(this);
  metricsLabel_->setObjectName("pairMetrics");
  metricsLabel_->setWordWrap(true);
  metricsLabel_->setToolTip(
      tr("The chosen pair over every texel and channel: RMSE, the relative squared error "
         "\u03a3(\u03c1 \u2212 \u03c1\u0302)\u00b2 / \u03a3\u03c1\u00b2 and the largest "
         "|\u03c1 \u2212 \u03c1\u0302|"));
  side->addWidget(metricsLabel_);
  side->addStretch(1);

  auto* body = new QHBoxLayout;
  body->addWidget(sideWidget);
  body->addWidget(canvas_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addWidget(bar);
  layout->addLayout(body, 1);

  connect(modes_, &QButtonGroup::idClicked, this,
          [this](int id) { document_->setDisplayMode(DisplayMode(id)); });
  connect(measure_, &QComboBox::currentIndexChanged, this,
          [this](int i) { setErrorMeasure(ErrorMeasure(i)); });
  connect(gain_, &QDoubleSpinBox::valueChanged, this,
          [this](double v) { document_->setDifferenceGain(v); });
  connect(exposure_, &QDoubleSpinBox::valueChanged, this,
          [this](double v) { document_->setExposure(v); });
  connect(exposureSlider_, &QSlider::valueChanged, this,
          [this](int q) { document_->setExposure(q / 4.0); });
  connect(gamma_, &QDoubleSpinBox::valueChanged, this,
          [this](double v) { document_->setGamma(v); });
  connect(fit, &QToolButton::clicked, this, &BtfView::fitToWindow);
  connect(one, &QToolButton::clicked, this,
          [this] { setZoom(1.0, QPointF(canvas_->width() / 2.0, canvas_->height() / 2.0)); });

  connect(document_, &StudioDocument::inputChanged, this, [this] {
    fitPending_ = true;
    rebuild();
    fitToWindow();
  });
  connect(document_, &StudioDocument::projectChanged, this, &BtfView::rebuild);
  connect(document_, &StudioDocument::pairChanged, this, &BtfView::rebuild);
  connect(document_, &StudioDocument::parametersChanged, this, &BtfView::updateFitted);
  connect(document_, &StudioDocument::lobeVisibilityChanged, this, [this] {
    if (!fitted_.empty()) updateEveryFitted();
  });
  connect(document_, &StudioDocument::displayChanged, this, [this] {
    syncControls();
    rebuildImage();
  });
  connect(document_, &StudioDocument::pickedTexelChanged, canvas_, qOverload<>(&QWidget::update));
  connect(document_, &StudioDocument::selectionChanged, canvas_, qOverload<>(&QWidget::update));
  syncControls();
  rebuild();
}

QWidget* BtfView::canvas() const {
  return canvas_;
}

void BtfView::syncControls() {
  const QSignalBlocker b1(gain_), b2(exposure_), b3(exposureSlider_), b4(gamma_), b5(measure_);
  measure_->setCurrentIndex(int(errorMeasure_));
  measure_->setEnabled(document_->displayMode() == DisplayMode::Error);
  if (auto* b = modes_->button(int(document_->displayMode()))) b->setChecked(true);
  gain_->setValue(document_->differenceGain());
  gain_->setEnabled(document_->displayMode() == DisplayMode::Difference);
  exposure_->setValue(document_->exposure());
  exposureSlider_->setValue(int(std::lround(document_->exposure() * 4.0)));
  gamma_->setValue(document_->gamma());
}

void BtfView::rebuild() {
  raw_.clear();
  fitted_.clear();
  if (document_->hasInput()) {
    const Sampling& S = document_->sampling();
    const int k = S.pairIndex(document_->lightIndex(), document_->viewIndex());
    raw_.resize(std::size_t(document_->width()) * document_->height() * 3);
    document_->store().readPair(k, raw_.data());
    const Direction& l = S.lights()[std::size_t(document_->lightIndex())];
    const Direction& v = S.views()[std::size_t(document_->viewIndex())];
    pairLabel_->setText(tr("Pair %1\nlight %2 (\u03b8 %3\u00b0, \u03c6 %4\u00b0)\nview %5 (\u03b8 "
                           "%6\u00b0, \u03c6 %7\u00b0)")
                            .arg(k)
                            .arg(document_->lightIndex())
                            .arg(l.thetaDeg, 0, 'f', 1)
                            .arg(l.phiDeg, 0, 'f', 1)
                            .arg(document_->viewIndex())
                            .arg(v.thetaDeg, 0, 'f', 1)
                            .arg(v.phiDeg, 0, 'f', 1));
    if (document_->hasProject()) {
      fitted_.resize(raw_.size());
      updateEveryFitted();
      return;  // updateFitted rebuilt the image
    }
  } else {
    pairLabel_->setText(tr("No input open"));
  }
  rebuildImage();
}

void BtfView::updateEveryFitted() {
  QVector<int> all(document_->width() * document_->height());
  std::iota(all.begin(), all.end(), 0);
  updateFitted(all);
}

void BtfView::updateFitted(const QVector<int>& texels) {
  if (!document_->hasProject() || fitted_.empty()) return rebuild();
  const Sampling& S = document_->sampling();
  const Eigen::Vector3d l = S.lights()[std::size_t(document_->lightIndex())].w;
  const Eigen::Vector3d v = S.views()[std::size_t(document_->viewIndex())].w;
  const ParameterLayout L = document_->layout();
  for (int t : texels) {
    // The shown lobes only (solo and hide in the lobe editor).
    const std::vector<double> x = document_->shownParams(t);
    const Eigen::Vector3d rgb = model::evaluate(L, x.data(), l, v);  // Eq. (8)
    for (int c = 0; c < 3; ++c) fitted_[std::size_t(t) * 3 + c] = float(rgb[c]);
  }
  rebuildImage();
}

void BtfView::setErrorMeasure(ErrorMeasure measure) {
  if (measure == errorMeasure_) return;
  errorMeasure_ = measure;
  syncControls();
  rebuildImage();
}

QRect BtfView::colourBarRect() const {
  const QRect r = canvas_->rect();
  // Beside the image where there is room, else over its right edge.
  const int besideImage = int(std::ceil(origin_.x() + document_->width() * zoom_)) + 16;
  const int x = std::min(r.right() - 84, besideImage);
  return QRect(x, 24, 14, std::max(40, r.height() - 60));
}

QString BtfView::errorUnit() const {
  return errorMeasure_ == ErrorMeasure::Relative ? tr("% of |\u03c1|")
                                                 : tr("|raw \u2212 fit| (input units)");
}

double BtfView::errorAt(int x, int y) const {
  if (fitted_.empty()) return 0.0;
  const std::size_t i = (std::size_t(y) * document_->width() + x) * 3;
  double d2 = 0.0, r2 = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double d = double(raw_[i + c]) - double(fitted_[i + c]);
    d2 += d * d;
    r2 += double(raw_[i + c]) * double(raw_[i + c]);
  }
  const double rms = std::sqrt(d2 / 3.0);
  if (errorMeasure_ == ErrorMeasure::Absolute) return rms;
  return 100.0 * rms / std::max(std::sqrt(r2 / 3.0), relativeFloor_);
}

void BtfView::updateMetrics() {
  metrics_ = {};
  errorScale_ = 0.0;
  relativeFloor_ = 0.0;
  if (fitted_.empty() || raw_.empty()) {
    metricsLabel_->setText(document_->hasInput() ? tr("(not fitted)") : QString());
    return;
  }
  double d2 = 0.0, r2 = 0.0, rmsMax = 0.0;
  for (std::size_t i = 0; i < raw_.size(); ++i) {
    const double d = double(raw_[i]) - double(fitted_[i]);
    d2 += d * d;
    r2 += double(raw_[i]) * double(raw_[i]);
    metrics_.maxAbs = std::max(metrics_.maxAbs, std::abs(d));
  }
  const int w = document_->width(), h = document_->height();
  for (std::size_t t = 0; t < raw_.size() / 3; ++t) {
    const float* r = raw_.data() + 3 * t;
    rmsMax = std::max(
        rmsMax, std::sqrt((double(r[0]) * r[0] + double(r[1]) * r[1] + double(r[2]) * r[2]) / 3.0));
  }
  relativeFloor_ = std::max(1e-3 * rmsMax, 1e-30);
  metrics_.rmse = std::sqrt(d2 / double(raw_.size()));
  metrics_.relativeSePercent = r2 > 0 ? 100.0 * d2 / r2 : 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) errorScale_ = std::max(errorScale_, errorAt(x, y));
  metricsLabel_->setText(tr("This pair:\nRMSE %1\nrel. SE %2 %\nmax |raw \u2212 fit| %3")
                             .arg(metrics_.rmse, 0, 'g', 4)
                             .arg(metrics_.relativeSePercent, 0, 'f', 3)
                             .arg(metrics_.maxAbs, 0, 'g', 4));
}

bool BtfView::showsImage() const {
  return !raw_.empty() && (document_->displayMode() == DisplayMode::Raw || !fitted_.empty());
}

Eigen::Vector3d BtfView::shownValue(int x, int y) const {
  if (!showsImage()) return Eigen::Vector3d::Zero();
  const std::size_t i = (std::size_t(y) * document_->width() + x) * 3;
  const Eigen::Vector3d rho(raw_[i], raw_[i + 1], raw_[i + 2]);
  if (document_->displayMode() == DisplayMode::Raw) return rho;
  const Eigen::Vector3d fit(fitted_[i], fitted_[i + 1], fitted_[i + 2]);
  if (document_->displayMode() == DisplayMode::Fitted) return fit;
  if (document_->displayMode() == DisplayMode::Error)
    return Eigen::Vector3d::Constant(errorAt(x, y));
  return differenceShown(rho, fit, document_->differenceGain());
}

void BtfView::rebuildImage() {
  if (!document_->hasInput()) {
    image_ = QImage();
    canvas_->update();
    return;
  }
  const int w = document_->width(), h = document_->height();
  image_ = QImage(w, h, QImage::Format_RGB32);
  image_.fill(QColor(0, 0, 0));
  updateMetrics();
  if (showsImage() && document_->displayMode() == DisplayMode::Error) {
    // Linear from 0 to the pair's largest error (the colour bar's top).
    const double scale = errorScale_ > 0 ? 1.0 / errorScale_ : 0.0;
    for (int y = 0; y < h; ++y) {
      auto* line = reinterpret_cast<QRgb*>(image_.scanLine(y));
      for (int x = 0; x < w; ++x) line[x] = falseColour(errorAt(x, y) * scale).rgb();
    }
  } else if (showsImage()) {
    const ToneMap tone = ToneMap::of(*document_);
    for (int y = 0; y < h; ++y) {
      auto* line = reinterpret_cast<QRgb*>(image_.scanLine(y));
      for (int x = 0; x < w; ++x) line[x] = tone.rgb(shownValue(x, y));
    }
  }
  canvas_->update();
}

QPointF BtfView::canvasFromTexel(const QPointF& texel) const {
  return origin_ + texel * zoom_;
}

QPointF BtfView::texelFromCanvas(const QPointF& px) const {
  return (px - origin_) / zoom_;
}

void BtfView::setZoom(double zoom, const QPointF& anchorPx) {
  zoom = std::clamp(zoom, 0.05, 256.0);
  const QPointF texel = texelFromCanvas(anchorPx);
  zoom_ = zoom;
  origin_ = anchorPx - texel * zoom_;
  fitPending_ = false;
  zoomLabel_->setText(QString("%1 %").arg(zoom_ * 100.0, 0, 'f', zoom_ < 1 ? 1 : 0));
  canvas_->update();
}

void BtfView::fitToWindow() {
  if (!document_->hasInput()) return;
  const double w = document_->width(), h = document_->height();
  // The right 100 px stay free for the Error mode's colour bar, in every mode
  // so that a mode switch keeps the zoom.
  const double z = std::max(
      0.05, std::min((canvas_->width() - 16 - kColourBarRoom) / w, (canvas_->height() - 16) / h));
  // Whole screen pixels per texel once magnified, so texels stay square.
  zoom_ = z >= 1.0 ? std::floor(z) : z;
  origin_ = QPointF((canvas_->width() - kColourBarRoom - w * zoom_) / 2.0,
                    (canvas_->height() - h * zoom_) / 2.0);
  zoomLabel_->setText(QString("%1 %").arg(zoom_ * 100.0, 0, 'f', zoom_ < 1 ? 1 : 0));
  fitPending_ = true;
  canvas_->update();
}

void BtfView::paintCanvas(QPainter& p) {
  const QRect r = canvas_->rect();
  p.fillRect(r, QColor(38, 38, 42));
  if (!document_->hasInput()) {
    p.setPen(QColor(170, 170, 170));
    p.drawText(r, Qt::AlignCenter,
               tr("Open a BTF or a project (Ctrl+O), or drop one here.\nFile \u25b8 Open Sample "
                  "opens the embedded @default material."));
    return;
  }
  const QRectF target(origin_, QSizeF(image_.width() * zoom_, image_.height() * zoom_));
  p.setRenderHint(QPainter::SmoothPixmapTransform, false);  // nearest-neighbour magnification
  p.drawImage(target, image_);
  p.setPen(QPen(QColor(90, 90, 96), 1.0));
  p.setBrush(Qt::NoBrush);
  p.drawRect(target.adjusted(-0.5, -0.5, 0.5, 0.5));
  if (!showsImage()) {
    p.setPen(QColor(200, 200, 200));
    p.drawText(target, Qt::AlignCenter | Qt::TextWordWrap,
               tr("No fitted project:\nrun a fit (F5) or open a .lobe"));
  }
  if (showsImage() && document_->displayMode() == DisplayMode::Error) {
    // The scale: 0 at the bottom, the pair's largest error at the top, and the unit.
    const QRect bar = colourBarRect();
    p.fillRect(QRect(bar.left() - 8, bar.top() - 8, 92, bar.height() + 36),
               QColor(38, 38, 42, 220));
    p.setPen(QColor(220, 220, 220));
    drawColourBar(p, bar, QString::number(errorScale_, 'g', 3), "0");
    p.drawText(QRect(r.right() - 200, bar.bottom() + 4, 196, 20), Qt::AlignRight, errorUnit());
  }
  p.setRenderHint(QPainter::Antialiasing, true);
  const QRect sel = document_->selection();
  if (!sel.isEmpty() || dragging_) {
    const QRectF s = dragging_ ? rubber_ : QRectF(sel.x(), sel.y(), sel.width(), sel.height());
    p.setPen(QPen(QColor(255, 255, 255), 1.0, Qt::DashLine));
    p.setBrush(QColor(90, 200, 250, 40));
    p.drawRect(QRectF(canvasFromTexel(s.topLeft()), canvasFromTexel(s.bottomRight())));
  }
  const int t = document_->pickedTexel();
  if (t >= 0 && t < document_->width() * document_->height()) {
    const QPointF a = canvasFromTexel(QPointF(t % document_->width(), t / document_->width()));
    const QRectF cell(a, QSizeF(zoom_, zoom_));
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(QColor(0, 0, 0), 3.0));
    p.drawRect(cell.adjusted(-2, -2, 2, 2));
    p.setPen(QPen(QColor(255, 214, 10), 1.5));
    p.drawRect(cell.adjusted(-2, -2, 2, 2));
  }
}

QString BtfView::describeTexel(int x, int y) const {
  const int i = (y * document_->width() + x) * 3;
  QString s = tr("texel (%1, %2) #%3   raw %4 %5 %6")
                  .arg(x)
                  .arg(y)
                  .arg(y * document_->width() + x)
                  .arg(raw_[std::size_t(i)], 0, 'g', 4)
                  .arg(raw_[std::size_t(i) + 1], 0, 'g', 4)
                  .arg(raw_[std::size_t(i) + 2], 0, 'g', 4);
  if (!fitted_.empty())
    s += tr("   fitted %1 %2 %3")
             .arg(fitted_[std::size_t(i)], 0, 'g', 4)
             .arg(fitted_[std::size_t(i) + 1], 0, 'g', 4)
             .arg(fitted_[std::size_t(i) + 2], 0, 'g', 4);
  s += tr("   zoom %1 %").arg(zoom_ * 100.0, 0, 'f', 0);
  return s;
}

void BtfView::canvasPress(QMouseEvent* e) {
  pressPx_ = lastPx_ = e->position();
  pressButton_ = e->button();
  dragging_ = false;
}

void BtfView::canvasMove(QMouseEvent* e) {
  const QPointF px = e->position();
  if (pressButton_ == Qt::MiddleButton || pressButton_ == Qt::RightButton) {
    origin_ += px - lastPx_;
    fitPending_ = false;
    canvas_->update();
  } else if (pressButton_ == Qt::LeftButton && document_->hasInput()) {
    if (!dragging_ && (px - pressPx_).manhattanLength() > 4) dragging_ = true;
    if (dragging_) {
      const QPointF a = texelFromCanvas(pressPx_), b = texelFromCanvas(px);
      // Whole texels from the one pressed to the one under the cursor.
      const double x0 = std::floor(std::min(a.x(), b.x())), y0 = std::floor(std::min(a.y(), b.y()));
      const double x1 = std::floor(std::max(a.x(), b.x())) + 1,
                   y1 = std::floor(std::max(a.y(), b.y())) + 1;
      rubber_ = QRectF(QPointF(x0, y0), QPointF(x1, y1))
                    .intersected(QRectF(0, 0, document_->width(), document_->height()));
      canvas_->update();
    }
  }
  lastPx_ = px;
  if (!document_->hasInput()) return;
  const QPointF t = texelFromCanvas(px);
  const int x = int(std::floor(t.x())), y = int(std::floor(t.y()));
  if (x >= 0 && y >= 0 && x < document_->width() && y < document_->height())
    emit pixelInfo(describeTexel(x, y));
}

void BtfView::canvasRelease(QMouseEvent* e) {
  if (e->button() != pressButton_) return;
  pressButton_ = Qt::NoButton;
  if (e->button() != Qt::LeftButton || !document_->hasInput()) return;
  if (dragging_) {
    dragging_ = false;
    document_->setSelection(
        QRect(int(rubber_.x()), int(rubber_.y()), int(rubber_.width()), int(rubber_.height())));
    canvas_->update();
    return;
  }
  const QPointF t = texelFromCanvas(e->position());
  const int x = int(std::floor(t.x())), y = int(std::floor(t.y()));
  if (x < 0 || y < 0 || x >= document_->width() || y >= document_->height()) return;
  document_->setSelection({});
  document_->setPickedTexel(y * document_->width() + x);
}

void BtfView::canvasWheel(QWheelEvent* e) {
  const double steps = e->angleDelta().y() / 120.0;
  if (steps == 0) return;
  double z = zoom_ * std::pow(1.25, steps);
  // Snap to whole magnifications above 1 so texels stay equal in size.
  if (z > 1.0) z = std::max(1.0, std::round(z));
  if (z == zoom_) z = zoom_ + (steps > 0 ? 1.0 : -1.0);
  setZoom(z, e->position());
  e->accept();
}

}  // namespace lobe::ui

#include "lobe/ui/fit/ErrorMapView.h"

#include <QMouseEvent>
#include <QPainter>
#include <algorithm>
#include <cmath>

#include "lobe/model/SrbfReference.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/views/FalseColour.h"

namespace lobe::ui {

namespace {

// Edits of more texels than this leave the map as it is until the next fit:
// the per-texel E_err runs on the GUI thread, a few milliseconds per texel at
// J = 8, Np = 3 on the 6561 pairs of UBO2003.
constexpr int kMaxLiveTexels = 8;

// The smallest E_err drawn: log10 of 0 is -inf, and below 1e-12 of the largest
// the difference is float round-off.
constexpr double kDynamicRange = 1e-12;

}  // namespace

ErrorMapView::ErrorMapView(StudioDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  setMinimumSize(160, 120);
  connect(doc_, &StudioDocument::parametersChanged, this, &ErrorMapView::texelsEdited);
  // A project that is not the running fit's (undo of "Fit", an opened file)
  // makes the map stale: it stays visible, marked, until the next fit.
  // A project that keeps its own map (Project::errorMap: a saved fit, or the
  // fit that undo or redo brings back) shows that one.
  connect(doc_, &StudioDocument::projectChanged, this, [this] {
    if (controller_ && controller_->isRunning()) return;
    if (showProjectMap()) return;
    if (!errors_.isEmpty()) stale_ = true;
    update();
  });
  connect(doc_, &StudioDocument::inputChanged, this, [this] {
    errors_.clear();
    level_ = -1;
    w_ = h_ = 0;
    rebuildImage();
  });
}

void ErrorMapView::setController(FitController* controller) {
  if (controller_) disconnect(controller_, nullptr, this, nullptr);
  controller_ = controller;
  if (!controller) return;
  connect(controller, &FitController::levelErrors, this, &ErrorMapView::setErrors);
  // The finished fit's project keeps its map, so a saved project shows it again:
  // that of the parameters as kept (project/StoredParameters.h), which the view
  // then shows; a project without one takes the fit's last map.
  connect(controller, &FitController::finished, this, [this] {
    if (!showProjectMap() && showsFinest() && !stale_) doc_->setErrorMap(errors_);
  });
  // A cancelled fit leaves the project as it was, and so its map.
  connect(controller, &FitController::cancelled, this, [this] {
    if (showProjectMap()) return;
    errors_.clear();
    level_ = -1;
    w_ = h_ = 0;
    stale_ = false;
    rebuildImage();
  });
}

void ErrorMapView::setErrors(int level, int width, int height, const QVector<float>& errors) {
  if (errors.size() != qsizetype(width) * height) return;
  level_ = level;
  stale_ = false;
  w_ = width;
  h_ = height;
  errors_ = errors;
  rebuildImage();
}

bool ErrorMapView::showProjectMap() {
  if (!doc_->hasProject()) return false;
  const std::vector<double>& kept = doc_->project().errorMap;
  if (kept.empty() || kept.size() != std::size_t(doc_->width()) * std::size_t(doc_->height()))
    return false;
  setErrors(doc_->pyramid().levelCount() - 1, doc_->width(), doc_->height(),
            QVector<float>(kept.begin(), kept.end()));
  return true;
}

bool ErrorMapView::showsFinest() const {
  return doc_->hasInput() && doc_->hasProject() && w_ == doc_->width() && h_ == doc_->height();
}

void ErrorMapView::texelsEdited(const QVector<int>& texels) {
  if (stale_ || !showsFinest() || texels.size() > kMaxLiveTexels) return;
  const ParameterLayout L = doc_->layout();
  for (int t : texels) {
    const std::vector<double> x = doc_->texelParams(t);
    const std::vector<float> rho = doc_->rawAbrdf(t);
    errors_[t] = float(model::objective(L, x.data(), doc_->sampling(), rho.data(), nullptr));
  }
  doc_->setErrorMap(errors_);
  rebuildImage();
}

void ErrorMapView::rebuildImage() {
  if (errors_.isEmpty()) {
    image_ = QImage();
    update();
    return;
  }
  const float hi = std::max(*std::max_element(errors_.begin(), errors_.end()), 0.0f);
  const double floor = hi > 0 ? hi * kDynamicRange : 1e-30;
  double lo = std::log10(hi > 0 ? double(hi) : 1.0);
  for (float e : errors_)
    if (e > 0) lo = std::min(lo, std::log10(std::max(double(e), floor)));
  logMin_ = lo;
  logMax_ = std::log10(hi > 0 ? double(hi) : 1.0);
  const double span = std::max(logMax_ - logMin_, 1e-9);
  image_ = QImage(w_, h_, QImage::Format_RGB32);
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x) {
      const double e = std::max(double(errors_[y * w_ + x]), floor);
      image_.setPixelColor(x, y, falseColour((std::log10(e) - logMin_) / span));
    }
  update();
}

QRect ErrorMapView::mapRect() const {
  // The colour bar takes the right 80 px, the caption a line below the map.
  const QRect area = rect().adjusted(4, 4, -80, -(fontMetrics().height() + 6));
  if (w_ <= 0 || h_ <= 0 || area.width() <= 0 || area.height() <= 0) return {};
  const double s = std::min(double(area.width()) / w_, double(area.height()) / h_);
  const QSize size(std::max(1, int(w_ * s)), std::max(1, int(h_ * s)));
  return QRect(area.topLeft(), size);
}

void ErrorMapView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().window());
  if (image_.isNull()) {
    p.drawText(rect(), Qt::AlignCenter, tr("No error map: run a fit"));
    return;
  }
  const QRect r = mapRect();
  p.drawImage(r, image_);  // nearest: one texel, one flat cell
  p.drawText(QRect(r.left(), r.bottom() + 3, width() - r.left(), fontMetrics().height() + 2),
             Qt::AlignLeft,
             stale_ ? tr("E_err of an earlier project (run a fit)")
                    : tr("E_err, level %1 (%2x%3)").arg(level_ + 1).arg(w_).arg(h_));
  // The colour bar: log10 E_err from bottom (min) to top (max).
  const QRect bar(width() - 70, 10, 14, std::max(20, height() - 40));
  const auto label = [](double v) { return QString::number(std::pow(10.0, v), 'g', 3); };
  drawColourBar(p, bar, label(logMax_), label(logMin_));
}

void ErrorMapView::mousePressEvent(QMouseEvent* event) {
  const QRect r = mapRect();
  if (!showsFinest() || !r.contains(event->position().toPoint())) return;
  const int x = std::clamp(int((event->position().x() - r.left()) * w_ / r.width()), 0, w_ - 1);
  const int y = std::clamp(int((event->position().y() - r.top()) * h_ / r.height()), 0, h_ - 1);
  doc_->setPickedTexel(y * w_ + x);
}

}  // namespace lobe::ui

#include "fit/FitChartView.h"

#include <QLineSeries>
#include <QLogValueAxis>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

namespace lobe::ui {

namespace {
// The log axis needs positive values; an exact fit (SE 0) is drawn at the floor.
constexpr double kSeFloor = 1e-6;
}  // namespace

// The chart is handed to QChartView's constructor: the one-argument constructor
// makes a default chart of its own, which setChart() would release, not delete.
FitChartView::FitChartView(QWidget* parent) : QChartView(new QChart, parent) {
  QChart* chart = this->chart();
  // Follow the application's palette (lobe-studio's is dark): a white chart in a
  // dark window dazzles.
  if (palette().color(QPalette::Window).lightness() < 128) {
    chart->setTheme(QChart::ChartThemeDark);
    chart->setBackgroundBrush(palette().color(QPalette::Base));
  }
  chart->setTitle(tr("SE ratio against fitting time"));
  chart->legend()->setAlignment(Qt::AlignBottom);
  time_ = new QValueAxis;
  time_->setTitleText(tr("fitting time (s)"));
  time_->setLabelFormat("%.3g");
  se_ = new QLogValueAxis;
  se_->setTitleText(tr("SE ratio (%)"));
  se_->setBase(10.0);
  se_->setLabelFormat("%.3g");
  chart->addAxis(time_, Qt::AlignBottom);
  chart->addAxis(se_, Qt::AlignLeft);
  setRenderHint(QPainter::Antialiasing);
  setMinimumHeight(240);
  fitAxes();
}

void FitChartView::beginRun(int run, const QString& label) {
  auto* s = new QLineSeries;
  s->setName(tr("run %1: %2").arg(run).arg(label));
  chart()->addSeries(s);
  s->attachAxis(time_);
  s->attachAxis(se_);
  series_.insert(run, s);
}

void FitChartView::addPoint(int run, double seconds, double seRatioPercent) {
  QLineSeries* s = series(run);
  if (!s || !std::isfinite(seconds) || !std::isfinite(seRatioPercent)) return;
  const double se = std::max(seRatioPercent, kSeFloor);
  s->append(seconds, se);
  maxT_ = std::max(maxT_, seconds);
  minSe_ = haveSe_ ? std::min(minSe_, se) : se;
  maxSe_ = haveSe_ ? std::max(maxSe_, se) : se;
  haveSe_ = true;
  fitAxes();
}

void FitChartView::clearFinished(int keepRun) {
  for (auto it = series_.begin(); it != series_.end();) {
    if (it.key() == keepRun) {
      ++it;
      continue;
    }
    chart()->removeSeries(it.value());
    delete it.value();
    it = series_.erase(it);
  }
  maxT_ = 1.0;
  haveSe_ = false;
  for (QLineSeries* s : series_)
    for (const QPointF& p : s->points()) {
      maxT_ = std::max(maxT_, p.x());
      minSe_ = haveSe_ ? std::min(minSe_, p.y()) : p.y();
      maxSe_ = haveSe_ ? std::max(maxSe_, p.y()) : p.y();
      haveSe_ = true;
    }
  fitAxes();
}

void FitChartView::fitAxes() {
  time_->setRange(0.0, maxT_ * 1.05);
  if (!haveSe_) {
    se_->setRange(0.1, 100.0);
    return;
  }
  // Whole decades around the data, so the log axis' labels are round numbers.
  const double lo = std::pow(10.0, std::floor(std::log10(minSe_)));
  double hi = std::pow(10.0, std::ceil(std::log10(maxSe_)));
  if (hi <= lo) hi = lo * 10.0;
  se_->setRange(lo, hi);
}

}  // namespace lobe::ui

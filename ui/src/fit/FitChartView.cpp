#include "fit/FitChartView.h"

#include <QLabel>
#include <QLegend>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

namespace lobe::ui {

namespace {
// The log axis needs positive values; an exact fit (SE 0) is drawn at the floor.
constexpr double kSeFloor = 1e-6;

// One hue per run, distinguishable on the dark chart.
const QColor kRunColours[] = {QColor(90, 170, 250), QColor(250, 160, 60), QColor(120, 210, 120),
                              QColor(230, 110, 200), QColor(200, 200, 90)};
const QColor kBestColour(255, 255, 255);
const QColor kMarkerColour(150, 150, 150);
// Keys above this are saved traces (FitPanel numbers them from 1001), not runs.
constexpr int kSavedRunKeys = 1000;
}  // namespace

NiceAxis niceTimeAxis(double maxSeconds) {
  const double m = std::max(maxSeconds, 1e-3);
  double step = std::pow(10.0, std::floor(std::log10(m)));
  for (double f : {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0})
    if (m / (f * step) <= 6.0) {
      step *= f;
      break;
    }
  const int intervals = std::max(1, int(std::ceil(m / step - 1e-9)));
  return {intervals * step, intervals + 1};
}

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
  chart->legend()->hide();  // legend_ instead: Qt's legend elides its entries
  chart->setMargins(QMargins(2, 2, 2, 2));
  time_ = new QValueAxis;
  time_->setTitleText(tr("fitting time (s)"));
  time_->setLabelFormat("%g");
  se_ = new QLogValueAxis;
  se_->setTitleText(tr("SE ratio (%)"));
  se_->setBase(10.0);
  se_->setLabelFormat("%g");
  se_->setMinorTickCount(8);
  chart->addAxis(time_, Qt::AlignBottom);
  chart->addAxis(se_, Qt::AlignLeft);
  setRenderHint(QPainter::Antialiasing);
  setMinimumHeight(200);
  legend_ = new QLabel;
  legend_->setObjectName("chartLegend");
  legend_->setWordWrap(true);
  legend_->setTextFormat(Qt::RichText);
  fitAxes();
  updateLegend();
}

// The legend lives in the panel's layout once placed there; otherwise it is ours.
FitChartView::~FitChartView() {
  if (legend_ && !legend_->parent()) delete legend_;
}

QLineSeries* FitChartView::addSeries(const QPen& pen) {
  auto* s = new QLineSeries;
  s->setPen(pen);
  chart()->addSeries(s);
  s->attachAxis(time_);
  s->attachAxis(se_);
  return s;
}

void FitChartView::beginRun(int run, const QString& label) {
  Run r;
  r.label = label;
  // By order of arrival, so that a saved trace and the runs after it differ.
  r.colour = kRunColours[std::size_t(runs_.size()) % std::size(kRunColours)];
  QPen best(kBestColour, 1.5, Qt::DashLine);
  r.best = addSeries(best);
  r.best->setName(tr("run %1: best so far").arg(run));
  runs_.insert(run, r);
  updateLegend();
}

void FitChartView::extendBest(Run& r, double t, double se) {
  QLineSeries* s = r.best;
  if (s->count() == 0) {
    s->append(t, se);
    r.bestSe = se;
    return;
  }
  if (se < r.bestSe) {
    s->append(t, r.bestSe);  // flat up to now, then the drop
    s->append(t, se);
    r.bestSe = se;
    return;
  }
  // No improvement: the flat segment grows (its last point moves right).
  const int n = int(s->count());
  if (n >= 2 && s->at(n - 1).y() == s->at(n - 2).y())
    s->replace(n - 1, QPointF(t, r.bestSe));
  else
    s->append(t, r.bestSe);
}

void FitChartView::addPoint(int run, double seconds, double seRatioPercent, int level,
                            bool finest) {
  auto it = runs_.find(run);
  if (it == runs_.end() || !std::isfinite(seconds) || !std::isfinite(seRatioPercent)) return;
  Run& r = *it;
  const double se = std::max(seRatioPercent, kSeFloor);
  if (level != r.level || r.levels.isEmpty()) {
    if (!r.levels.isEmpty()) {
      r.starts.push_back(seconds);
      QLineSeries* m = addSeries(QPen(kMarkerColour, 1.0, Qt::DotLine));
      m->setName(tr("run %1: level %2 starts").arg(run).arg(level + 1));
      m->append(seconds, minSe_);
      m->append(seconds, maxSe_);
      r.markers.push_back(m);
    }
    QLineSeries* c = addSeries(QPen(r.colour, 2.0));
    c->setName(tr("run %1 (%2), level %3").arg(run).arg(r.label).arg(level + 1));
    r.levels.push_back(c);
    r.level = level;
  }
  r.levels.back()->append(seconds, se);
  if (finest) extendBest(r, seconds, se);
  ++r.points;
  maxT_ = std::max(maxT_, seconds);
  minSe_ = haveSe_ ? std::min(minSe_, se) : se;
  maxSe_ = haveSe_ ? std::max(maxSe_, se) : se;
  haveSe_ = true;
  fitAxes();
}

void FitChartView::addTrace(int run, const QString& label, const nlohmann::json& trace) {
  if (!trace.is_array() || trace.empty()) return;
  beginRun(run, label);
  int finest = 0;
  for (const auto& p : trace)
    if (p.is_object()) finest = std::max(finest, p.value("level", 0));
  for (const auto& p : trace)
    if (p.is_object()) {
      const int level = p.value("level", 0);
      addPoint(run, p.value("t", 0.0), p.value("se_ratio_percent", 0.0), level, level == finest);
    }
}

void FitChartView::clearFinished(int keepRun) {
  for (auto it = runs_.begin(); it != runs_.end();) {
    if (it.key() == keepRun) {
      ++it;
      continue;
    }
    QList<QLineSeries*> all = it->levels + it->markers;
    all.push_back(it->best);
    for (QLineSeries* s : all) {
      chart()->removeSeries(s);
      delete s;
    }
    it = runs_.erase(it);
  }
  maxT_ = 1.0;
  haveSe_ = false;
  for (const Run& r : runs_)
    for (QLineSeries* s : r.levels)
      for (const QPointF& p : s->points()) {
        maxT_ = std::max(maxT_, p.x());
        minSe_ = haveSe_ ? std::min(minSe_, p.y()) : p.y();
        maxSe_ = haveSe_ ? std::max(maxSe_, p.y()) : p.y();
        haveSe_ = true;
      }
  fitAxes();
  updateLegend();
}

QList<QLineSeries*> FitChartView::levelCurves(int run) const {
  return runs_.contains(run) ? runs_[run].levels : QList<QLineSeries*>{};
}

QLineSeries* FitChartView::bestSoFar(int run) const {
  return runs_.contains(run) ? runs_[run].best : nullptr;
}

QVector<double> FitChartView::levelStarts(int run) const {
  return runs_.contains(run) ? runs_[run].starts : QVector<double>{};
}

int FitChartView::pointCount(int run) const {
  return runs_.contains(run) ? runs_[run].points : 0;
}

QList<QPointF> FitChartView::points(int run) const {
  QList<QPointF> all;
  for (QLineSeries* s : levelCurves(run)) all += s->points();
  return all;
}

void FitChartView::fitAxes() {
  const NiceAxis t = niceTimeAxis(maxT_);
  time_->setRange(0.0, t.max);
  time_->setTickCount(t.ticks);
  double lo = 0.1, hi = 100.0;
  if (haveSe_) {
    // Whole decades around the data, so the log axis' labels are round numbers.
    lo = std::pow(10.0, std::floor(std::log10(minSe_)));
    hi = std::pow(10.0, std::ceil(std::log10(maxSe_)));
    if (hi <= lo) hi = lo * 10.0;
  }
  se_->setRange(lo, hi);
  for (Run& r : runs_)
    for (QLineSeries* m : r.markers) {
      const double x = m->at(0).x();
      m->replace({QPointF(x, lo), QPointF(x, hi)});
    }
}

void FitChartView::updateLegend() {
  QString html = tr("SE ratio against fitting time. ");
  for (auto it = runs_.cbegin(); it != runs_.cend(); ++it) {
    const QString name =
        (it.key() > kSavedRunKeys ? QString() : tr("run %1: ").arg(it.key())) + it->label;
    html += tr("<span style='color:%1'>&#9644;</span>&nbsp;%2 ")
                .arg(it->colour.name(), name.toHtmlEscaped().replace(' ', "&nbsp;"));
  }
  html +=
      tr("<span style='color:%1'>- -</span>&nbsp;best&nbsp;so&nbsp;far&nbsp;(finest&nbsp;level) "
         "<span style='color:%2'>&#8942;</span>&nbsp;level&nbsp;start "
         "(one curve per level)")
          .arg(kBestColour.name(), kMarkerColour.name());
  legend_->setText(html);
}

}  // namespace lobe::ui

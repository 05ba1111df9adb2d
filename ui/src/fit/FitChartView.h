#pragma once
// The fit panel's live chart: SE ratio (log axis) against fitting time, one
// line per run, kept after the run for comparison (legend: J, Np, param).

#include <QChartView>
#include <QMap>

class QLineSeries;
class QLogValueAxis;
class QValueAxis;

namespace lobe::ui {

class FitChartView : public QChartView {
  Q_OBJECT

 public:
  explicit FitChartView(QWidget* parent = nullptr);

  void beginRun(int run, const QString& label);
  void addPoint(int run, double seconds, double seRatioPercent);
  // Removes every run but the one in progress (if any).
  void clearFinished(int keepRun);
  QLineSeries* series(int run) const { return series_.value(run, nullptr); }
  int runCount() const { return int(series_.size()); }

 private:
  void fitAxes();

  QValueAxis* time_;
  QLogValueAxis* se_;
  QMap<int, QLineSeries*> series_;
  double maxT_ = 1.0, minSe_ = 1.0, maxSe_ = 100.0;
  bool haveSe_ = false;
};

}  // namespace lobe::ui

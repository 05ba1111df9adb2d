#pragma once
// The fit panel's live chart: SE ratio (log axis) against fitting time. A run
// is drawn as one curve per pyramid level (a level starts from the upsampled
// coarser fit, whose error on the finer data is higher: one line through both
// reads as divergence), a dotted vertical line where each level begins, and
// the best SE so far on the finest level (the errors of coarser levels are
// on other data, not comparable), which never rises. Earlier runs stay for
// comparison. The legend is a word-wrapped label (legend(), placed by the
// panel under the chart), so it is never elided.

#include <QChartView>
#include <QLabel>
#include <QMap>
#include <QPointer>
#include <QVector>
#include <nlohmann/json.hpp>

class QLineSeries;
class QLogValueAxis;
class QValueAxis;

namespace lobe::ui {

class FitChartView : public QChartView {
  Q_OBJECT

 public:
  explicit FitChartView(QWidget* parent = nullptr);
  ~FitChartView() override;

  void beginRun(int run, const QString& label);
  // One sample; `level` is the pyramid level being fitted (coarsest 0),
  // `finest` whether it is the last one (only those enter the best so far).
  void addPoint(int run, double seconds, double seRatioPercent, int level = 0, bool finest = true);
  // A finished run from a project's report "trace" ([{t, se_ratio_percent,
  // level}, ...], docs/CLI.md): the chart of a reopened project.
  void addTrace(int run, const QString& label, const nlohmann::json& trace);
  // Removes every run but the one in progress (if any).
  void clearFinished(int keepRun);
  int runCount() const { return int(runs_.size()); }

  // What is drawn, for tests: the run's curves (one per level, in order), its
  // best-so-far line, the times where a level after the first began, and the
  // number of samples.
  QList<QLineSeries*> levelCurves(int run) const;
  QLineSeries* bestSoFar(int run) const;
  QVector<double> levelStarts(int run) const;
  int pointCount(int run) const;
  QList<QPointF> points(int run) const;  // every level's samples, in order
  QValueAxis* timeAxis() const { return time_; }
  QLogValueAxis* seAxis() const { return se_; }
  QLabel* legend() const { return legend_; }

 private:
  struct Run {
    QString label;
    QColor colour;
    QList<QLineSeries*> levels;
    QList<QLineSeries*> markers;  // the level boundaries, two points each
    QVector<double> starts;
    QLineSeries* best = nullptr;
    double bestSe = 0.0;
    int level = -1, points = 0;
  };
  QLineSeries* addSeries(const QPen& pen);
  void extendBest(Run& r, double seconds, double se);
  void fitAxes();
  void updateLegend();

  QValueAxis* time_;
  QLogValueAxis* se_;
  QMap<int, Run> runs_;
  QPointer<QLabel> legend_;
  double maxT_ = 1.0, minSe_ = 1.0, maxSe_ = 100.0;
  bool haveSe_ = false;
};

// The end of a time axis and its tick count: ticks at 1, 2 or 5 x 10^k
// steps, at most 6 intervals, the end a whole step at or above `maxSeconds`.
struct NiceAxis {
  double max = 1.0;
  int ticks = 2;
};
NiceAxis niceTimeAxis(double maxSeconds);

}  // namespace lobe::ui

// The fit chart tells the truth (docs/GUI.md, "Fitting"): samples of three
// levels, each starting far above where the previous one ended (the upsampled
// guess on finer data), become one curve per level with a boundary at each
// level's start; the best-so-far line is the finest level's running minimum
// and never rises;
// the time axis ticks at round steps; the axis titles and the legend are not
// elided at the panel's default size; a project's saved trace draws the same;
// the time-left estimate follows the level sizes.

#include <QLabel>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QValueAxis>
#include <QtTest>

#include "fit/FitChartView.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/FitPanel.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

struct Sample {
  double t, se;
  int level;
};

// Three levels: each starts at 900-1000 % and falls; the finest ends near 8 %.
std::vector<Sample> spikyRun() {
  std::vector<Sample> s;
  double t = 0.0;
  for (int level = 0; level < 3; ++level)
    for (int i = 0; i < 12; ++i, t += 0.37)
      s.push_back({t, (1000.0 - 40.0 * level) * std::pow(0.55, i) + 2.0 + 3.0 * level, level});
  return s;
}

}  // namespace

class FitChartTest : public QObject {
  Q_OBJECT

 private slots:
  void oneCurvePerLevelAndABestThatNeverRises() {
    FitChartView chart;
    chart.beginRun(1, "J=8 Np=3 optimized");
    const std::vector<Sample> run = spikyRun();
    for (const Sample& s : run) chart.addPoint(1, s.t, s.se, s.level, s.level == 2);
    QCOMPARE(int(chart.levelCurves(1).size()), 3);
    for (QLineSeries* c : chart.levelCurves(1)) QCOMPARE(int(c->count()), 12);
    QCOMPARE(chart.pointCount(1), int(run.size()));
    // The boundaries: where levels 2 and 3 began.
    const QVector<double> starts = chart.levelStarts(1);
    QCOMPARE(int(starts.size()), 2);
    QCOMPARE(starts[0], run[12].t);
    QCOMPARE(starts[1], run[24].t);
    // No curve joins the end of one level to the spike at the next one.
    for (QLineSeries* c : chart.levelCurves(1)) {
      const QList<QPointF> p = c->points();
      for (int i = 1; i < p.size(); ++i) QVERIFY(p[i].y() < p[i - 1].y());
    }
    // Best so far, on the finest level (the coarser ones' errors are on other
    // data, lower here): starts with it, never rises, ends at its minimum, at
    // the last time.
    const QList<QPointF> best = chart.bestSoFar(1)->points();
    double minimum = run.back().se;
    for (const Sample& s : run)
      if (s.level == 2) minimum = std::min(minimum, s.se);
    QVERIFY(minimum > run[11].se);  // the coarse level ended lower: it is not the best
    QCOMPARE(best.front().x(), run[24].t);
    QCOMPARE(best.front().y(), run[24].se);
    for (int i = 1; i < best.size(); ++i) {
      QVERIFY2(best[i].y() <= best[i - 1].y(), qPrintable(QString("rises at %1").arg(i)));
      QVERIFY(best[i].x() >= best[i - 1].x());
    }
    QCOMPARE(best.back().y(), minimum);
    QCOMPARE(best.back().x(), run.back().t);
    // Round ticks: 0 to 15 s in steps of 5 (the run ends at 13 s).
    QCOMPARE(chart.timeAxis()->max(), 15.0);
    QCOMPARE(chart.timeAxis()->tickCount(), 4);
    QCOMPARE(chart.seAxis()->min(), 1.0);
    QCOMPARE(chart.seAxis()->max(), 10000.0);  // whole decades above the 1002 % start
  }

  void niceTimeAxes() {
    const struct {
      double in, max;
      int ticks;
    } cases[] = {{0.7, 0.8, 5},   {1.0, 1.0, 6},   {5.66, 6.0, 7},
                 {13.0, 15.0, 4}, {42.0, 50.0, 6}, {487.0, 500.0, 6}};
    for (const auto& c : cases) {
      const NiceAxis a = niceTimeAxis(c.in);
      QVERIFY2(a.max >= c.in, qPrintable(QString::number(c.in)));
      QCOMPARE(a.max, c.max);
      QCOMPARE(a.ticks, c.ticks);
    }
  }

  void titlesAndLegendAreNotElidedAtTheDefaultSize() {
    StudioDocument doc;
    FitPanel panel(&doc);
    panel.resize(panel.sizeHint());
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    auto* chart = panel.findChild<FitChartView*>("chart");
    QVERIFY(chart);
    chart->beginRun(1, "J=8 Np=3 optimized");
    for (const Sample& s : spikyRun()) chart->addPoint(1, s.t, s.se, s.level);
    QTest::qWait(50);
    const QRectF plot = chart->chart()->plotArea();
    QVERIFY(plot.width() > 50 && plot.height() > 50);
    // Qt Charts elides an axis title to the plot area's length along it.
    const QFontMetrics ft(chart->timeAxis()->titleFont());
    QVERIFY2(ft.horizontalAdvance(chart->timeAxis()->titleText()) < plot.width(),
             qPrintable(QString("plot %1 wide").arg(plot.width())));
    const QFontMetrics fs(chart->seAxis()->titleFont());
    QVERIFY2(fs.horizontalAdvance(chart->seAxis()->titleText()) < plot.height(),
             qPrintable(QString("plot %1 high").arg(plot.height())));
    // The legend wraps instead of eliding: all of it fits in the space it has.
    QLabel* legend = chart->legend();
    QVERIFY(legend->isVisible());
    QVERIFY(legend->wordWrap());
    QVERIFY(legend->text().contains("run&nbsp;1:&nbsp;J=8&nbsp;Np=3&nbsp;optimized"));
    QVERIFY(legend->text().contains("best&nbsp;so&nbsp;far"));
    QVERIFY(legend->text().contains("level&nbsp;start"));
    QVERIFY2(legend->heightForWidth(legend->width()) <= legend->height(),
             qPrintable(QString("legend %1x%2 needs %3")
                            .arg(legend->width())
                            .arg(legend->height())
                            .arg(legend->heightForWidth(legend->width()))));
  }

  void aSavedTraceDrawsTheSame() {
    nlohmann::json trace = nlohmann::json::array();
    for (const Sample& s : spikyRun())
      trace.push_back({{"t", s.t}, {"se_ratio_percent", s.se}, {"level", s.level}, {"pass", 0}});
    FitChartView chart;
    chart.addTrace(1001, "saved", trace);
    QCOMPARE(int(chart.levelCurves(1001).size()), 3);
    QCOMPARE(int(chart.levelStarts(1001).size()), 2);
    QCOMPARE(chart.pointCount(1001), int(trace.size()));
  }

  void timeLeftFollowsTheLevelSizes() {
    // Levels of 1, 4, 16 and 64 texels (85 in all).
    const std::vector<double> texels = {1, 4, 16, 64};
    // Half of level 3 done (1 + 4 + 8 = 13 of 85) in 13 s: 72 s to go.
    QCOMPARE(estimateSecondsLeft(texels, 2, 0.5, 13.0), 72.0);
    // All but the finest (21 of 85) in 21 s: 64 s to go; at the end, none.
    QCOMPARE(estimateSecondsLeft(texels, 3, 0.0, 21.0), 64.0);
    QCOMPARE(estimateSecondsLeft(texels, 3, 1.0, 85.0), 0.0);
    QCOMPARE(estimateSecondsLeft(texels, 0, 0.0, 0.0), -1.0);  // nothing yet
  }
};

QTEST_MAIN(FitChartTest)
#include "FitChartTest.moc"

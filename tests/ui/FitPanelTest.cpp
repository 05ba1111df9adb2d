// The fit panel driven through its widgets: Start runs a fit on a worker
// thread while the event loop keeps ticking (no stall over 100 ms), the chart
// and the progress bars move, the error map follows, and the result becomes
// the document's project through an undoable "Fit". Pause stops the fit's
// clock and its samples; Resume finishes it.

#include <QChartView>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QtTest>
#include <set>

#include "FitTestUtil.h"
#include "fit/FitChartView.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/fit/ErrorMapView.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/fit/FitPanel.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

FitChartView* chartOf(FitPanel& panel) {
  return panel.findChild<FitChartView*>("chart");
}

// The samples of the current run, every level's curve in order.
QList<QPointF> runPoints(FitPanel& panel) {
  FitChartView* chart = chartOf(panel);
  return chart ? chart->points(panel.controller()->runIndex()) : QList<QPointF>{};
}

void setModel(FitPanel& panel, int J, int Np) {
  panel.findChild<QSpinBox*>("lobes")->setValue(J);
  panel.findChild<QSpinBox*>("variates")->setValue(Np);
}

}  // namespace

class FitPanelTest : public QObject {
  Q_OBJECT

 private slots:
  void startFitsWithoutStallingAndUndoes();
  void pauseStopsTheClockAndResumeFinishes();
  void cancelLeavesTheProjectAlone();
};

void FitPanelTest::startFitsWithoutStallingAndUndoes() {
  StudioDocument doc;
  doc.openInput("@default:8");  // 8x8: a fit long enough for the chart to grow (4x4 ends in ~0.1 s)
  FitPanel panel(&doc);
  ErrorMapView map(&doc);
  map.setController(panel.controller());
  // The editor too, so the stall probe also covers its refresh on the new project.
  LobeEditor editor(&doc);
  editor.setFitController(panel.controller());
  doc.setPickedTexel(3);
  panel.resize(500, 800);
  panel.show();
  map.show();
  editor.show();
  setModel(panel, 2, 1);
  auto* start = panel.findChild<QPushButton*>("start");
  auto* levelBar = panel.findChild<QProgressBar*>("levelProgress");
  auto* texelBar = panel.findChild<QProgressBar*>("texelProgress");
  QVERIFY(start && levelBar && texelBar);
  QVERIFY(start->isEnabled());

  QSignalSpy finished(panel.controller(), &FitController::finished);
  QSignalSpy failed(panel.controller(), &FitController::failed);
  QSignalSpy errors(panel.controller(), &FitController::levelErrors);
  // Samples of what the widgets show, taken by the event loop as the fit runs.
  std::vector<int> points;
  std::set<int> levelValues, texelValues;
  std::set<QString> timeLeftTexts;
  auto* timeLeft = panel.findChild<QLabel*>("timeLeft");
  QVERIFY(timeLeft);
  QTimer sampler;
  QObject::connect(&sampler, &QTimer::timeout, [&] {
    points.push_back(int(runPoints(panel).size()));
    levelValues.insert(levelBar->value());
    texelValues.insert(texelBar->value());
    if (timeLeft->text().contains(" s ")) timeLeftTexts.insert(timeLeft->text());
  });
  // The first paint (the chart's) is not the fit's: the probe starts after it.
  QVERIFY(QTest::qWaitForWindowExposed(&panel));
  QTest::qWait(200);
  test::StallProbe probe;
  probe.start();
  sampler.start(50);
  QTest::mouseClick(start, Qt::LeftButton);
  QVERIFY(doc.busy());
  QVERIFY(!start->isEnabled());
  QVERIFY2(finished.wait(300000),
           qPrintable(failed.isEmpty() ? "no result" : failed.front().front().toString()));
  probe.stop();
  sampler.stop();
  qInfo(
      "fit: %d probe ticks, longest event-loop gap %.1f ms without the run-queue wait (%.1f ms "
      "wall, GUI thread CPU in it: %.1f ms), %zu samples",
      probe.ticks(), probe.maxGapMs(), probe.maxGapWallMs(), probe.maxGapCpuMs(), points.size());
  QVERIFY2(probe.maxGapMs() < test::kStallBoundMs,
           qPrintable(QString("stall of %1 ms").arg(probe.maxGapMs())));
  QVERIFY(failed.isEmpty());

  // The chart gained points over time (never lost any), the bars moved.
  QVERIFY(points.size() >= 4);
  QVERIFY(std::is_sorted(points.begin(), points.end()));
  QVERIFY(std::set<int>(points.begin(), points.end()).size() >= 3);
  QVERIFY(levelValues.size() >= 2);
  QVERIFY(texelValues.size() >= 2);
  QVERIFY(runPoints(panel).size() >= 3);
  const int run = panel.controller()->runIndex();
  FitChartView* chart = chartOf(panel);
  QVERIFY(!chart->levelCurves(run).isEmpty());
  QVERIFY(chart->levelCurves(run).front()->name().contains("J=2 Np=1"));

  // The chart of the live fit: one curve per level, a boundary where each later
  // level began, and a best-so-far line that never rises.
  // (A level so quick that no sample of it reached the GUI has no curve.)
  const int curves = int(chart->levelCurves(run).size());
  QVERIFY2(curves >= 2 && curves <= doc.pyramid().levelCount(),
           qPrintable(QString::number(curves)));
  const QVector<double> starts = chart->levelStarts(run);
  QCOMPARE(int(starts.size()), curves - 1);
  QVERIFY(std::is_sorted(starts.begin(), starts.end()));
  const QList<QPointF> best = chart->bestSoFar(run)->points();
  QVERIFY(!best.isEmpty());
  for (int i = 1; i < best.size(); ++i) QVERIFY(best[i].y() <= best[i - 1].y());
  QVERIFY(timeLeftTexts.size() >= 2);

  // A project with the CLI's report, whose SE ratio an independent evaluation
  // of the stored (half-rounded) parameters reproduces.
  QVERIFY(doc.hasProject());
  QVERIFY(!doc.busy());
  const Project& p = doc.project();
  QCOMPARE(p.settings.lobes, 2);
  QCOMPARE(p.settings.variates, 1);
  QCOMPARE(int(p.levels.size()) + 1, doc.pyramid().levelCount());
  for (const char* key : {"se_ratio_percent", "psnr_db", "compression_ratio", "bytes_params",
                          "bytes_raw", "fit_seconds", "lobes", "variates", "parameterization",
                          "levels", "trace", "backend", "threads", "seed", "version"})
    QVERIFY2(p.report.contains(key), key);
  QCOMPARE(p.report["backend"].get<std::string>(), std::string("cpu"));
  const double se = test::storedSeRatioPercent(doc, p);
  QVERIFY2(std::abs(se - p.report["se_ratio_percent"].get<double>()) <= 1e-3 * se,
           qPrintable(QString("report %1, recomputed %2")
                          .arg(p.report["se_ratio_percent"].get<double>())
                          .arg(se)));

  // The error map shows the finest level's E_err of the fitted parameters.
  QVERIFY(errors.count() >= 2);
  QCOMPARE(map.mapWidth(), doc.width());
  QCOMPARE(map.mapHeight(), doc.height());
  for (int t = 0; t < doc.width() * doc.height(); ++t) {
    const double e = test::texelError(doc, t, doc.texelParams(t));
    QVERIFY2(
        std::abs(map.errors()[t] - e) <= 2e-3 * e + 1e-9,
        qPrintable(QString("texel %1: map %2, reference %3").arg(t).arg(map.errors()[t]).arg(e)));
  }

  // "Fit" is one undo step back to no project, and redo brings it back.
  const std::vector<double> fitted = p.params;
  const std::vector<double> fitted3 = doc.texelParams(3);
  QCOMPARE(doc.undoStack()->count(), 1);
  // An edit of one texel updates its entry of the map.
  {
    std::vector<double> x = doc.texelParams(3);
    x[doc.layout().lambda(0, 0)] += 3.0;
    doc.setTexelParams({3}, x);
    const double e = test::texelError(doc, 3, x);
    QVERIFY(std::abs(map.errors()[3] - e) <= 1e-6 * e);
    doc.setTexelParams({3}, fitted3);
  }
  QVERIFY(!map.isStale());
  doc.undoStack()->undo();
  QVERIFY(!doc.hasProject());
  QVERIFY(map.isStale());
  doc.undoStack()->redo();
  QVERIFY(doc.hasProject());
  QVERIFY(doc.project().params == fitted);
  // The editor shows the fitted texel.
  QVERIFY(editor.findChild<QLabel*>("seLabel")->text().startsWith(
      QString::number(doc.texelSeRatioPercent(3), 'f', 4)));
}

void FitPanelTest::pauseStopsTheClockAndResumeFinishes() {
  StudioDocument doc;
  doc.openInput("@default:8");
  FitPanel panel(&doc);
  panel.show();
  setModel(panel, 2, 2);
  auto* start = panel.findChild<QPushButton*>("start");
  auto* pause = panel.findChild<QPushButton*>("pause");
  auto* resume = panel.findChild<QPushButton*>("resume");
  QSignalSpy paused(panel.controller(), &FitController::pausedChanged);
  QSignalSpy finished(panel.controller(), &FitController::finished);
  QSignalSpy progress(panel.controller(), &FitController::progress);
  QTest::mouseClick(start, Qt::LeftButton);
  QTRY_VERIFY_WITH_TIMEOUT(runPoints(panel).size() >= 3, 120000);
  QVERIFY(pause->isEnabled());
  QVERIFY(!resume->isEnabled());
  QTest::mouseClick(pause, Qt::LeftButton);
  QVERIFY(paused.wait(60000));
  QCOMPARE(paused.back().front().toBool(), true);
  QVERIFY(finished.isEmpty());
  QVERIFY(resume->isEnabled());
  QVERIFY(doc.busy());

  const int count = int(runPoints(panel).size());
  const double lastT = runPoints(panel).back().x();
  const int events = int(progress.count());
  QTest::qWait(1500);
  // Paused: no new samples and the fit's clock did not move.
  QCOMPARE(int(runPoints(panel).size()), count);
  QCOMPARE(runPoints(panel).back().x(), lastT);
  QCOMPARE(int(progress.count()), events);

  // New smoothness weights while paused apply to the rest of the fit.
  auto* betaMu = panel.findChild<QLineEdit*>("betaMu");
  QVERIFY(betaMu->isEnabled());
  betaMu->setText("0.002");
  QTest::mouseClick(resume, Qt::LeftButton);
  QVERIFY(finished.wait(300000));
  QVERIFY(doc.hasProject());
  QCOMPARE(doc.project().report["smooth"][0].get<double>(), 0.002);
  QCOMPARE(doc.project().hierarchy["smooth"][0].get<double>(), 0.002);
  QVERIFY(runPoints(panel).size() > count);
  // The 1.5 s pause is not fitting time: the samples continue without a jump
  // (they come several times a second).
  const QList<QPointF> pts = runPoints(panel);
  for (int i = count; i < pts.size(); ++i)
    QVERIFY2(
        pts[i].x() - pts[i - 1].x() < 1.0,
        qPrintable(QString("gap %1 s after sample %2").arg(pts[i].x() - pts[i - 1].x()).arg(i)));
  QVERIFY(pts[count].x() >= lastT);
  const double fitSeconds = doc.project().report["fit_seconds"].get<double>();
  QVERIFY(fitSeconds >= pts.back().x() - 1e-6);
  QVERIFY(fitSeconds < pts.back().x() + 1.0);
}

void FitPanelTest::cancelLeavesTheProjectAlone() {
  StudioDocument doc;
  doc.openInput("@default:8");
  doc.setProject(test::handMadeProject(doc, 1, 1));
  const std::vector<double> before = doc.project().params;
  FitPanel panel(&doc);
  panel.show();
  setModel(panel, 2, 2);
  auto* start = panel.findChild<QPushButton*>("start");
  auto* cancel = panel.findChild<QPushButton*>("cancel");
  QSignalSpy cancelled(panel.controller(), &FitController::cancelled);
  QSignalSpy finished(panel.controller(), &FitController::finished);
  QVERIFY(!cancel->isEnabled());
  QTest::mouseClick(start, Qt::LeftButton);
  QTRY_VERIFY_WITH_TIMEOUT(runPoints(panel).size() >= 2, 120000);
  QVERIFY(cancel->isEnabled());
  QTest::mouseClick(cancel, Qt::LeftButton);
  QVERIFY(cancelled.wait(60000));
  QVERIFY(finished.isEmpty());
  QVERIFY(!doc.busy());
  QVERIFY(!panel.controller()->isRunning());
  QVERIFY(start->isEnabled());
  QVERIFY(doc.project().params == before);
  QCOMPARE(doc.undoStack()->count(), 0);
  // The progress shows no level of a fit that is no more.
  auto* levelBar = panel.findChild<QProgressBar*>("levelProgress");
  auto* texelBar = panel.findChild<QProgressBar*>("texelProgress");
  QCOMPARE(levelBar->value(), 0);
  QCOMPARE(texelBar->value(), 0);
  QVERIFY(panel.findChild<QLabel*>("timeLeft")->text().isEmpty());
}

QTEST_MAIN(FitPanelTest)
#include "FitPanelTest.moc"

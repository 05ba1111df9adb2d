// The fit panel with the gl backend: the worker thread makes its own headless
// OpenGL 4.3 context (GlGradientBackend's, owned by that thread) and the fit
// runs on the compute shaders while the GUI thread stays free. Runs under
// Xvfb (tests/ui/CMakeLists.txt); no GL context is a failure, not a skip.

#include <QComboBox>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QtTest>

#include "FitTestUtil.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/fit/FitPanel.h"

using namespace lobe;
using namespace lobe::ui;

class FitPanelGlTest : public QObject {
  Q_OBJECT

 private slots:
  void glBackendFitsOnTheWorker();
};

void FitPanelGlTest::glBackendFitsOnTheWorker() {
  StudioDocument doc;
  doc.openInput("@default:2");
  FitPanel panel(&doc);
  panel.show();
  test::chooseSmallestFit(panel, "gl");
  QSignalSpy finished(panel.controller(), &FitController::finished);
  QSignalSpy failed(panel.controller(), &FitController::failed);
  QSignalSpy message(panel.controller(), &FitController::message);
  // The first paint (the chart's) is not the fit's: the probe starts after it.
  QVERIFY(QTest::qWaitForWindowExposed(&panel));
  QTest::qWait(200);
  test::StallProbe probe;
  probe.start();
  QTest::mouseClick(panel.findChild<QPushButton*>("start"), Qt::LeftButton);
  QVERIFY2(finished.wait(300000),
           qPrintable(failed.isEmpty() ? "no result" : failed.front().front().toString()));
  probe.stop();
  qInfo(
      "gl fit: longest event-loop gap %.1f ms without the run-queue wait (%.1f ms wall, GUI "
      "thread CPU in it: %.1f ms), ending %.0f ms after the start",
      probe.maxGapMs(), probe.maxGapWallMs(), probe.maxGapCpuMs(), probe.maxGapEndMs());
  QVERIFY2(message.isEmpty(),
           qPrintable(message.isEmpty() ? "" : message.front().front().toString()));
  QVERIFY(doc.hasProject());
  QCOMPARE(doc.project().report["backend"].get<std::string>(), std::string("gl"));
  QVERIFY(!doc.project().report["gl_renderer"].get<std::string>().empty());
  QVERIFY2(probe.maxGapMs() < test::kStallBoundMs,
           qPrintable(QString("stall of %1 ms").arg(probe.maxGapMs())));
  // The GL fit agrees with the scalar reference: its reported SE ratio is
  // that of the stored parameters.
  const double se = test::storedSeRatioPercent(doc, doc.project());
  QVERIFY(std::abs(se - doc.project().report["se_ratio_percent"].get<double>()) <= 1e-3 * se);
}

QTEST_MAIN(FitPanelGlTest)
#include "FitPanelGlTest.moc"

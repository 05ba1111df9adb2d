// The gl backend without OpenGL: the worker's headless context cannot be made
// (glvnd is pointed at no EGL vendor library, so no driver, Mesa or other,
// loads), the panel says so and the fit runs on the cpu backend instead.

#include <QComboBox>
#include <QLabel>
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

class FitFallbackTest : public QObject {
  Q_OBJECT

 private slots:
  void glWithoutOpenGlFallsBackToCpu();
};

void FitFallbackTest::glWithoutOpenGlFallsBackToCpu() {
  // Read by libglvnd when the first EGL display is opened, which is this fit's.
  qputenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/no-egl-vendor.json");
  StudioDocument doc;
  doc.openInput("@default:2");
  FitPanel panel(&doc);
  panel.show();
  test::chooseSmallestFit(panel, "gl");
  QSignalSpy message(panel.controller(), &FitController::message);
  QSignalSpy finished(panel.controller(), &FitController::finished);
  QTest::mouseClick(panel.findChild<QPushButton*>("start"), Qt::LeftButton);
  QVERIFY(finished.wait(300000));
  QCOMPARE(message.count(), 1);
  const QString text = message.front().front().toString();
  QVERIFY2(text.contains("OpenGL 4.3") && text.contains("using the cpu backend"), qPrintable(text));
  QVERIFY(doc.hasProject());
  QCOMPARE(doc.project().report["backend"].get<std::string>(), std::string("cpu"));
  QVERIFY(!doc.project().report.contains("gl_renderer"));
}

QTEST_MAIN(FitFallbackTest)
#include "FitFallbackTest.moc"

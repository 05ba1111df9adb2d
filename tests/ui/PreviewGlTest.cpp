// The 3D preview renders under Xvfb: in the widget's own GL
// 4.3 core context, the fitted material on each mesh and the measured data
// beside it come out lit (not black), light handles move the light, and a
// real fit looks like its data: the two halves' mean colours agree.

#include <QOpenGLWidget>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>

#include "UiTestUtil.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/PreviewView.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

struct Stats {
  double litFraction = 0;         // pixels with any channel above 20 / 255
  Eigen::Vector3d mean{0, 0, 0};  // over lit pixels, 0..255
};

Stats stats(const QImage& image) {
  Stats s;
  int lit = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const QRgb c = image.pixel(x, y);
      if (std::max({qRed(c), qGreen(c), qBlue(c)}) <= 20) continue;
      ++lit;
      s.mean += Eigen::Vector3d(qRed(c), qGreen(c), qBlue(c));
    }
  s.litFraction = double(lit) / double(image.width() * image.height());
  if (lit) s.mean /= lit;
  return s;
}

void settle() {
  for (int i = 0; i < 8; ++i) {
    QCoreApplication::processEvents();
    QTest::qWait(25);
  }
}

// The measured data is read off the paint path; its half appears once it is in.
bool measuredShown(PreviewView* view) {
  for (int i = 0; i < 1200 && (view->measuredLoading() || view->rawFrame().isNull()); ++i) {
    view->update();
    QTest::qWait(25);
  }
  return !view->measuredLoading() && !view->rawFrame().isNull();
}

}  // namespace

class PreviewGlTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;

 private slots:
  void initTestCase() { test::isolateSettings("PreviewGlTest"); }

  void rendersEveryMeshLit() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.openPath("@default"));
    w.document()->setProject(test::randomProject(*w.document(), 5));
    PreviewView* view = w.previewView();
    for (auto mesh : {PreviewView::MeshKind::Sphere, PreviewView::MeshKind::Plane,
                      PreviewView::MeshKind::Cloth}) {
      view->setMesh(mesh);
      view->update();
      settle();
      QVERIFY2(view->glProblem().isEmpty(), qPrintable(view->glProblem()));
      QVERIFY(measuredShown(view));
      QVERIFY(!view->glRenderer().isEmpty());
      const Stats fitted = stats(view->fittedFrame()), raw = stats(view->rawFrame());
      QVERIFY2(fitted.litFraction > 0.05, qPrintable(QString::number(fitted.litFraction)));
      QVERIFY2(raw.litFraction > 0.05, qPrintable(QString::number(raw.litFraction)));
      // What reached the screen is the frame (the widget's framebuffer).
      const Stats screen = stats(view->grabFramebuffer());
      QVERIFY(screen.litFraction > 0.05);
    }
    // Turning light 1 towards the back and dropping light 2 darkens the front.
    view->setMesh(PreviewView::MeshKind::Sphere);
    view->update();
    settle();
    const double before =
        stats(view->fittedFrame()).mean.sum() * stats(view->fittedFrame()).litFraction;
    view->setLightCount(1);
    view->setLight(0, {10.0, 180.0, 1.0});
    settle();
    const double after =
        stats(view->fittedFrame()).mean.sum() * stats(view->fittedFrame()).litFraction;
    QVERIFY2(after < 0.8 * before, qPrintable(QString("%1 -> %2").arg(before).arg(after)));
    // Without the raw side there is one full-width frame.
    view->setSideBySide(false);
    settle();
    QVERIFY(view->rawFrame().isNull());
    QCOMPARE(view->fittedFrame().width(), int(view->width() * view->devicePixelRatioF()));

    // A repaint with nothing changed shows the last frame again (no render).
    view->setLight(0, {40.0, 20.0, 1.0});  // the front lit again
    settle();
    const QImage shown = view->fittedFrame();
    const int reused = view->reusedFrames();
    view->update();
    settle();
    QVERIFY(view->reusedFrames() > reused);
    QCOMPARE(view->fittedFrame(), shown);
    // Solo of lobe 1 (the lobe editor's) renders the one lobe: a darker frame.
    const auto energy = [](const QImage& im) {
      return stats(im).mean.sum() * stats(im).litFraction;
    };
    w.document()->setLobeSoloed(0, true);
    settle();
    QVERIFY(view->fittedFrame() != shown);
    QVERIFY2(energy(view->fittedFrame()) < 0.8 * energy(shown),
             qPrintable(QString("%1 -> %2").arg(energy(shown)).arg(energy(view->fittedFrame()))));
    w.document()->showEveryLobe();
    settle();
    QCOMPARE(view->fittedFrame(), shown);
    w.setSavePrompt([] { return QMessageBox::Discard; });
  }

  // A real fit against its data: the preview's halves look alike.
  void fittedLooksLikeRaw() {
    const QString project = test::fitDefaultProject(tmp_.path());
    QVERIFY(!project.isEmpty());
    MainWindow w;
    w.setAutosaveInterval(0);
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY2(w.openPath(project), qPrintable(w.lastError()));
    PreviewView* view = w.previewView();
    view->setMesh(PreviewView::MeshKind::Plane);
    view->update();
    settle();
    QVERIFY2(view->glProblem().isEmpty(), qPrintable(view->glProblem()));
    QVERIFY(measuredShown(view));
    const Stats fitted = stats(view->fittedFrame()), raw = stats(view->rawFrame());
    QVERIFY(fitted.litFraction > 0.2 && raw.litFraction > 0.2);
    QVERIFY2(std::abs(fitted.litFraction - raw.litFraction) < 0.05,
             qPrintable(QString("%1 vs %2").arg(fitted.litFraction).arg(raw.litFraction)));
    for (int c = 0; c < 3; ++c)
      QVERIFY2(std::abs(fitted.mean[c] - raw.mean[c]) < 0.12 * raw.mean[c] + 4,
               qPrintable(QString("channel %1: fitted %2, raw %3")
                              .arg(c)
                              .arg(fitted.mean[c])
                              .arg(raw.mean[c])));
  }
};

QTEST_MAIN(PreviewGlTest)
#include "PreviewGlTest.moc"

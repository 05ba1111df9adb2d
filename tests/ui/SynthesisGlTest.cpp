// Section 6.3's texture synthesis in lobe-studio (docs/GUI.md): the Large Surface
// dock shows tiling beside the synthesized S with less repetition, and the 3D
// preview's Synthesize toggle renders the surface through S, synthesized off the GUI
// thread (tiling until it arrives, stale syntheses dropped). Under Xvfb; saves the
// captures to $LOBE_SCREENSHOT_DIR (docs/screenshots when making the docs).

#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QImage>
#include <QSpinBox>
#include <QTemporaryDir>
#include <QTest>

#include "FitTestUtil.h"
#include "UiTestUtil.h"
#include "lobe/io/Input.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/LargeSurfaceView.h"
#include "lobe/ui/views/PreviewView.h"

using namespace lobe;
using namespace lobe::ui;

class SynthesisGlTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;
  QString outDir_, project_;

  void save(const QImage& image, const QString& name) {
    QVERIFY2(!image.isNull(), qPrintable(name));
    QVERIFY2(image.save(QDir(outDir_).filePath(name)), qPrintable(name));
  }

  // Paints until `done` holds (a minute at most under load).
  template <typename F>
  static bool paintUntil(PreviewView* pv, F done) {
    for (int i = 0; i < 2400 && !done(); ++i) {
      pv->update();
      QTest::qWait(25);
    }
    if (!done()) return false;
    pv->update();
    ui::test::settle();
    return true;
  }

  static bool openWindow(MainWindow& window, const QString& project) {
    window.setAutosaveInterval(0);
    window.resize(1680, 1020);
    window.show();
    return QTest::qWaitForWindowExposed(&window) && window.openPath(project);
  }

  // The preview floating at a fixed size, the measured half read.
  static PreviewView* floatPreview(MainWindow& window) {
    QDockWidget* preview = window.panel("preview");
    if (!preview) return nullptr;
    preview->setFloating(true);
    preview->resize(1100, 520);
    ui::test::settle();
    PreviewView* pv = window.previewView();
    if (!paintUntil(pv, [pv] { return !pv->measuredLoading() && !pv->rawFrame().isNull(); }))
      return nullptr;
    return pv;
  }

  // The S the preview synthesizes, computed here on the GUI thread.
  static synth::CoordinateMap synchronousSynthesis(const StudioDocument& doc, int samples) {
    const Project& p = doc.project();
    return PreviewView::surfaceSynthesis(p.settings.layout(), p.width, p.height, p.params, samples);
  }

 private slots:
  void initTestCase() {
    ui::test::isolateSettings("SynthesisGlTest");
    outDir_ = ui::test::screenshotDir(tmp_.path());
    project_ = ui::test::fitDefaultProject(tmp_.path());
    QVERIFY(!project_.isEmpty());
  }

  void largeSurfaceAndPreview() {
    MainWindow window;
    QVERIFY(openWindow(window, project_));
    StudioDocument* doc = window.document();
    // The pair of the BTF view's screenshots: lit from 45 degrees, seen from 30.
    const auto k = io::nearestPair(doc->sampling(), Direction::fromDegrees(45, 30),
                                   Direction::fromDegrees(30, 210));
    doc->setPair(k.light, k.view);
    doc->setExposure(1.0);

    QDockWidget* dock = window.panel("largesurface");
    QVERIFY(dock);
    dock->setFloating(true);
    dock->resize(1000, 560);
    dock->show();
    ui::test::settle();
    auto* view = window.panelContent("largesurface")->findChild<LargeSurfaceView*>();
    QVERIFY(view);
    view->repaint();
    QCOMPARE(view->samplesAcross(), 4);
    QVERIFY(std::abs(view->tiledRepetition() - 1.0) < 1e-6);
    qInfo("large surface: repetition %.3f tiled, %.3f synthesized", view->tiledRepetition(),
          view->synthesizedRepetition());
    QVERIFY2(view->synthesizedRepetition() < 0.5,
             qPrintable(QString::number(view->synthesizedRepetition())));
    save(window.panelContent("largesurface")->grab().toImage(), "large-surface.png");
    dock->setFloating(false);

    PreviewView* pv = floatPreview(window);
    QVERIFY(pv);
    QVERIFY2(pv->glProblem().isEmpty(), qPrintable(pv->glProblem()));
    QWidget* panel = window.panelContent("preview");
    auto* mesh = panel->findChild<QComboBox*>("previewMesh");
    auto* synthesis = panel->findChild<QCheckBox*>("previewSynthesis");
    QVERIFY(mesh && synthesis);
    mesh->setCurrentIndex(int(PreviewView::MeshKind::Plane));
    pv->setTiling(4.0);  // one synthesized surface of 4 x 4 samples
    synthesis->setChecked(true);
    QVERIFY(pv->synthesis());
    QVERIFY(paintUntil(pv, [pv] { return pv->shownSynthesis() != nullptr; }));
    const QImage through = pv->fittedFrame();
    QVERIFY(!through.isNull());
    save(pv->grabFramebuffer(), "preview-synthesis.png");
    synthesis->setChecked(false);
    pv->update();
    ui::test::settle();
    QVERIFY(pv->fittedFrame() != through);  // S changes what the plane shows
    window.panel("preview")->setFloating(false);
  }

  // The toggle's synthesis runs on a pool thread: the paint that starts it returns
  // at once and shows tiling, the GUI thread's event loop keeps running (a 10 ms
  // timer keeps ticking) until S arrives, and the S shown is the one computed
  // synchronously. A newer request (another surface size, the toggle off) drops the
  // S of an older one that arrives late.
  void synthesisRunsOffTheGuiThread() {
    MainWindow window;
    QVERIFY(openWindow(window, project_));
    PreviewView* pv = floatPreview(window);
    QVERIFY(pv);
    QVERIFY2(pv->glProblem().isEmpty(), qPrintable(pv->glProblem()));
    const StudioDocument& doc = *window.document();
    // The Large Surface dock synthesizes its own map on the GUI thread when shown
    // (docs/GUI.md): closed here, so that the probe sees the preview alone.
    window.panel("largesurface")->close();
    // A small fitted half alone, and a surface of 8 x 8 samples: the paint that starts
    // the synthesis (a render on a software GL) ends well before the synthesis does.
    window.panel("preview")->resize(320, 240);
    pv->setSideBySide(false);
    pv->setSurfaceSamples(8);
    pv->setMesh(PreviewView::MeshKind::Plane);
    pv->setTiling(4.0);
    QVERIFY(paintUntil(pv, [pv] { return !pv->fittedFrame().isNull(); }));
    const QImage tiled = pv->fittedFrame();

    // The probe stops when S arrives, before the paint that uploads it (a render on
    // a software GL is a stall of its own, not the synthesis').
    lobe::test::StallProbe probe;
    connect(pv, &PreviewView::synthesisArrived, &probe, [&probe] { probe.stop(); });
    pv->setSynthesis(true);
    pv->repaint();  // starts the synthesis; renders the tiled surface meanwhile
    QVERIFY(pv->synthesisRunning());
    QVERIFY(!pv->shownSynthesis());
    QVERIFY(pv->fittedFrame() == tiled);
    QElapsedTimer clock;
    clock.start();
    probe.start();
    while (pv->synthesisRunning() && clock.elapsed() < 60000) QTest::qWait(5);
    QVERIFY(!pv->synthesisRunning());
    qInfo(
        "synthesis: %lld ms on the pool; %d probe ticks on the GUI thread, longest gap %.1f ms "
        "without the run-queue wait (%.1f ms wall)",
        clock.elapsed(), probe.ticks(), probe.maxGapMs(), probe.maxGapWallMs());
    QVERIFY(probe.ticks() >= 10);
    QVERIFY2(probe.maxGapMs() < lobe::test::kStallBoundMs,
             qPrintable(QString("stall of %1 ms").arg(probe.maxGapMs())));
    QVERIFY(paintUntil(pv, [pv] { return pv->shownSynthesis() != nullptr; }));
    const synth::CoordinateMap sync = synchronousSynthesis(doc, 8);
    QCOMPARE(pv->shownSynthesis()->width, sync.width);
    QCOMPARE(pv->shownSynthesis()->height, sync.height);
    QVERIFY(pv->shownSynthesis()->xy == sync.xy);
    QVERIFY(pv->fittedFrame() != tiled);

    // 2 samples, then 3 before the first arrives: the 2-sample S is dropped.
    const int dropped = pv->droppedSyntheses();
    pv->setSurfaceSamples(2);
    pv->repaint();
    QVERIFY(pv->synthesisRunning());
    QVERIFY(!pv->shownSynthesis());  // tiling while the new S is made
    QVERIFY(pv->fittedFrame() == tiled);
    pv->setSurfaceSamples(3);
    pv->repaint();
    QVERIFY(paintUntil(pv, [pv, dropped] {
      return pv->droppedSyntheses() == dropped + 1 && pv->shownSynthesis() != nullptr;
    }));
    QVERIFY(pv->shownSynthesis()->xy == synchronousSynthesis(doc, 3).xy);

    // The toggle off while a synthesis runs: its S never shows.
    pv->setSurfaceSamples(4);
    pv->repaint();
    QVERIFY(pv->synthesisRunning());
    pv->setSynthesis(false);
    QVERIFY(paintUntil(pv, [pv, dropped] { return pv->droppedSyntheses() == dropped + 2; }));
    QVERIFY(!pv->shownSynthesis());
    QVERIFY(pv->fittedFrame() == tiled);
  }
};

QTEST_MAIN(SynthesisGlTest)
#include "SynthesisGlTest.moc"

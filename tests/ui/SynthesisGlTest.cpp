// Section 6.3's texture synthesis in lobe-studio (docs/GUI.md): the Large Surface
// dock shows tiling beside the synthesized S with less repetition, and the 3D
// preview's Synthesize toggle renders the surface through S. Under Xvfb; saves the
// captures to $LOBE_SCREENSHOT_DIR (docs/screenshots when making the docs).

#include <QCheckBox>
#include <QComboBox>
#include <QDockWidget>
#include <QImage>
#include <QSpinBox>
#include <QTemporaryDir>
#include <QTest>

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

 private slots:
  void initTestCase() {
    test::isolateSettings("SynthesisGlTest");
    outDir_ = test::screenshotDir(tmp_.path());
    project_ = test::fitDefaultProject(tmp_.path());
    QVERIFY(!project_.isEmpty());
  }

  void largeSurfaceAndPreview() {
    MainWindow window;
    window.setAutosaveInterval(0);
    window.resize(1680, 1020);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window) && window.openPath(project_));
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
    test::settle();
    auto* view = window.panelContent("largesurface")->findChild<LargeSurfaceView*>();
    QVERIFY(view);
    view->repaint();
    QCOMPARE(view->samplesAcross(), 4);
    QVERIFY(std::abs(view->tiledRepetition() - 1.0) < 1e-6);
    QVERIFY2(view->synthesizedRepetition() < 0.5,
             qPrintable(QString::number(view->synthesizedRepetition())));
    save(window.panelContent("largesurface")->grab().toImage(), "large-surface.png");
    dock->setFloating(false);

    QDockWidget* preview = window.panel("preview");
    QVERIFY(preview);
    preview->setFloating(true);
    preview->resize(1100, 520);
    test::settle();
    PreviewView* pv = window.previewView();
    QVERIFY2(pv->glProblem().isEmpty(), qPrintable(pv->glProblem()));
    for (int i = 0; i < 1200 && (pv->measuredLoading() || pv->rawFrame().isNull()); ++i) {
      pv->update();
      QTest::qWait(25);
    }
    QWidget* panel = window.panelContent("preview");
    auto* mesh = panel->findChild<QComboBox*>("previewMesh");
    auto* synthesis = panel->findChild<QCheckBox*>("previewSynthesis");
    QVERIFY(mesh && synthesis);
    mesh->setCurrentIndex(int(PreviewView::MeshKind::Plane));
    pv->setTiling(4.0);  // one synthesized surface of 4 x 4 samples
    synthesis->setChecked(true);
    QVERIFY(pv->synthesis());
    pv->update();
    test::settle();
    const QImage through = pv->fittedFrame();
    QVERIFY(!through.isNull());
    save(pv->grabFramebuffer(), "preview-synthesis.png");
    synthesis->setChecked(false);
    pv->update();
    test::settle();
    QVERIFY(pv->fittedFrame() != through);  // S changes what the plane shows
    preview->setFloating(false);
  }
};

QTEST_MAIN(SynthesisGlTest)
#include "SynthesisGlTest.moc"

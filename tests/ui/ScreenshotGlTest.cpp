// Screenshots of every main view (docs/screenshots) under Xvfb: a real fit of
// @default (made by the CLI), opened in the main window, a texel picked, each
// view grabbed. Writes to $LOBE_SCREENSHOT_DIR (docs/screenshots when making
// the docs), else to a temporary folder. Each image must be drawn: not empty,
// not a single colour.

#include <QComboBox>
#include <QDockWidget>
#include <QImage>
#include <QOpenGLWidget>
#include <QSet>
#include <QSignalSpy>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>

#include "UiTestUtil.h"
#include "lobe/io/Input.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/fit/FitPanel.h"
#include "lobe/ui/views/BtfView.h"
#include "lobe/ui/views/PreviewView.h"
#include "lobe/ui/views/SliceView.h"

using namespace lobe;
using namespace lobe::ui;

class ScreenshotGlTest : public QObject {
  Q_OBJECT

 private:
  QTemporaryDir tmp_;
  QString outDir_;
  QString project_;

  static int distinctColours(const QImage& image) {
    QSet<QRgb> colours;
    const QImage im = image.convertToFormat(QImage::Format_RGB32);
    for (int y = 0; y < im.height(); y += 2)
      for (int x = 0; x < im.width(); x += 2) colours.insert(im.pixel(x, y));
    return int(colours.size());
  }

  void save(const QImage& image, const QString& name) {
    QVERIFY2(!image.isNull(), qPrintable(name));
    QVERIFY2(image.width() >= 200 && image.height() >= 150, qPrintable(name));
    QVERIFY2(distinctColours(image) > 50, qPrintable(name + ": looks empty"));
    const QString path = QDir(outDir_).filePath(name);
    QVERIFY2(image.save(path), qPrintable(path));
  }

 private slots:
  void initTestCase() {
    test::isolateSettings("ScreenshotGlTest");
    outDir_ = test::screenshotDir(tmp_.path());
    project_ = test::fitDefaultProject(tmp_.path());
    QVERIFY(!project_.isEmpty());
  }

  void screenshots() {
    MainWindow::applyStudioStyle();
    MainWindow window;
    window.setAutosaveInterval(0);
    window.resize(1680, 1020);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QVERIFY2(window.openPath(project_), qPrintable(window.lastError()));
    StudioDocument* doc = window.document();
    QVERIFY(doc->hasProject());
    // A texel on a glossy top, lit from 45 degrees and seen from 30.
    const auto pair = io::nearestPair(doc->sampling(), Direction::fromDegrees(45, 30),
                                      Direction::fromDegrees(30, 210));
    doc->setPair(pair.light, pair.view);
    doc->setPickedTexel(13 * doc->width() + 18);
    doc->setExposure(1.0);
    // A fit from the Fit panel, so the live chart and the error map are drawn too.
    QDockWidget* fitDock = window.panel("fit");
    QVERIFY(fitDock);
    auto* fitPanel = qobject_cast<FitPanel*>(window.panelContent("fit"));
    QVERIFY(fitPanel);
    QSignalSpy finished(fitPanel->controller(), &FitController::finished);
    fitPanel->controller()->start(fitPanel->request());
    QVERIFY(finished.wait(900000));
    doc->setPickedTexel(13 * doc->width() + 18);
    test::settle();
    save(window.grab().toImage(), "main-window.png");
    save(window.panelContent("fit")->grab().toImage(), "fit-panel.png");
    QDockWidget* errorDock = window.panel("errormap");
    QVERIFY(errorDock);
    errorDock->setFloating(true);
    errorDock->resize(520, 420);
    test::settle();
    save(window.panelContent("errormap")->grab().toImage(), "error-map.png");
    errorDock->setFloating(false);

    const struct {
      DisplayMode mode;
      const char* file;
    } modes[] = {{DisplayMode::Raw, "btf-raw.png"},
                 {DisplayMode::Fitted, "btf-fitted.png"},
                 {DisplayMode::Difference, "btf-difference.png"},
                 {DisplayMode::Error, "btf-error.png"}};
    for (const auto& m : modes) {
      doc->setDisplayMode(m.mode);
      test::settle();
      save(window.btfView()->grab().toImage(), m.file);
    }
    doc->setDisplayMode(DisplayMode::Raw);

    // The slice dock on its own, large enough to read.
    QDockWidget* slices = window.panel("slices");
    QVERIFY(slices);
    slices->setFloating(true);
    slices->resize(900, 860);
    test::settle();
    save(window.sliceView()->grab().toImage(), "slices.png");
    window.sliceView()->setVoronoi(true);
    test::settle();
    save(window.sliceView()->grab().toImage(), "slices-voronoi.png");
    window.sliceView()->setVoronoi(false);
    // Lobe 1 alone (solo in the lobe editor).
    doc->setLobeSoloed(0, true);
    test::settle();
    save(window.sliceView()->grab().toImage(), "slices-solo.png");
    doc->showEveryLobe();
    slices->setFloating(false);

    // The lobe editor on its own: lobe 1 current, its cross-section below the table.
    QDockWidget* lobes = window.panel("lobes");
    QVERIFY(lobes);
    lobes->setFloating(true);
    lobes->resize(760, 900);
    auto* editor = qobject_cast<LobeEditor*>(window.panelContent("lobes"));
    QVERIFY(editor);
    editor->setCurrentLobe(0);
    test::settle();
    save(window.panelContent("lobes")->grab().toImage(), "lobe-editor.png");
    lobes->setFloating(false);

    QDockWidget* preview = window.panel("preview");
    QVERIFY(preview);
    preview->setFloating(true);
    preview->resize(1100, 520);
    test::settle();
    PreviewView* view = window.previewView();
    QVERIFY2(view->glProblem().isEmpty(), qPrintable(view->glProblem()));
    // The measured half is read off the paint path: wait until it is shown.
    for (int i = 0; i < 1200 && (view->measuredLoading() || view->rawFrame().isNull()); ++i) {
      view->update();
      QTest::qWait(25);
    }
    QVERIFY(!view->rawFrame().isNull());
    // Driven through the panel's own controls, so the captures show them right.
    auto* mesh = window.panelContent("preview")->findChild<QComboBox*>("previewMesh");
    auto* order = window.panelContent("preview")->findChild<QComboBox*>("previewMode");
    QVERIFY(mesh && order);
    const struct {
      PreviewView::MeshKind mesh;
      int order;
      const char* file;
    } renders[] = {{PreviewView::MeshKind::Sphere, 1, "preview-sphere.png"},
                   {PreviewView::MeshKind::Cloth, 1, "preview-cloth.png"},
                   {PreviewView::MeshKind::Plane, 0, "preview-plane-filter.png"},
                   {PreviewView::MeshKind::Plane, 1, "preview-plane.png"}};
    for (const auto& r : renders) {
      mesh->setCurrentIndex(int(r.mesh));
      order->setCurrentIndex(r.order);
      QCOMPARE(view->mesh(), r.mesh);
      view->update();
      test::settle();
      save(view->grabFramebuffer(), r.file);
    }
    save(window.panelContent("preview")->grab().toImage(), "preview-panel.png");
    preview->setFloating(false);
  }
};

QTEST_MAIN(ScreenshotGlTest)
#include "ScreenshotGlTest.moc"

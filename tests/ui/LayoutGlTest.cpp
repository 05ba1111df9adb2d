// The main window on three screens (docs/GUI.md, "Any screen"). ctest runs it
// as ui.LayoutGlTest.1366x768, ui.LayoutGlTest.1920x1080 and
// ui.LayoutGlTest.1920x1080.scale2 (QT_SCALE_FACTOR=2), each under an Xvfb
// screen of that size, with a fitted @default project open. With each panel
// brought to the front in turn, it checks the geometry (not pixels): the window
// lies inside the screen's available area, and no visible widget is cut by its
// parent, squeezed below its minimum size hint (cut text) or overlapping a
// sibling. Widgets inside a scroll area's viewport may extend past it: they
// scroll. The window is saved as layout-<name>.png to $LOBE_SCREENSHOT_DIR.

#include <QAbstractScrollArea>
#include <QAbstractSpinBox>
#include <QComboBox>
#include <QDockWidget>
#include <QLabel>
#include <QMainWindow>
#include <QPushButton>
#include <QScreen>
#include <QTemporaryDir>
#include <QTest>
#include <QToolButton>

#include "UiTestUtil.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

QString describe(const QWidget* w) {
  QString s = QString::fromLatin1(w->metaObject()->className());
  if (!w->objectName().isEmpty()) s += " '" + w->objectName() + "'";
  if (const auto* l = qobject_cast<const QLabel*>(w)) s += " \"" + l->text().left(40) + "\"";
  if (const auto* b = qobject_cast<const QAbstractButton*>(w)) s += " \"" + b->text() + "\"";
  QStringList chain;
  for (const QWidget* p = w->parentWidget(); p && !p->isWindow(); p = p->parentWidget())
    if (!p->objectName().isEmpty()) chain.prepend(p->objectName());
  return s + " in " + chain.join('/');
}

// Widgets whose text a too-small size cuts.
bool carriesText(const QWidget* w) {
  if (const auto* l = qobject_cast<const QLabel*>(w)) return !l->wordWrap() && !l->text().isEmpty();
  if (const auto* b = qobject_cast<const QAbstractButton*>(w)) return !b->text().isEmpty();
  return qobject_cast<const QComboBox*>(w) || qobject_cast<const QAbstractSpinBox*>(w);
}

// A parent whose children legitimately lie outside it: the content of a
// scroll area moves under its viewport.
bool scrolls(const QWidget* parent) {
  return parent->objectName() == "qt_scrollarea_viewport" ||
         qobject_cast<const QAbstractScrollArea*>(parent->parentWidget()) != nullptr;
}

// A dock tabbed behind another one: QMainWindow parks it outside the window
// (it keeps isVisible()); it is not on screen, so it is checked when in front.
bool parkedTab(const QWidget* w) {
  const auto* dock = qobject_cast<const QDockWidget*>(w);
  const auto* window = dock ? qobject_cast<const QMainWindow*>(dock->parentWidget()) : nullptr;
  return window && !window->rect().intersects(dock->geometry()) &&
         !window->tabifiedDockWidgets(const_cast<QDockWidget*>(dock)).isEmpty();
}

void checkTree(const QWidget* parent, QStringList& problems) {
  QList<const QWidget*> shown;
  for (const QObject* o : parent->children()) {
    const auto* w = qobject_cast<const QWidget*>(o);
    if (!w || w->isWindow() || !w->isVisible() || parkedTab(w)) continue;
    shown.push_back(w);
    const QRect g = w->geometry();
    if (!scrolls(parent) && !parent->rect().contains(g))
      problems << QString("%1 at %2,%3 %4x%5 is cut by its parent (%6x%7)")
                      .arg(describe(w))
                      .arg(g.x())
                      .arg(g.y())
                      .arg(g.width())
                      .arg(g.height())
                      .arg(parent->width())
                      .arg(parent->height());
    const QSize hint = w->minimumSizeHint().boundedTo(w->maximumSize());
    if (carriesText(w) && hint.isValid() &&
        (w->width() < hint.width() || w->height() < hint.height()))
      problems << QString("%1 is %2x%3, below its minimum %4x%5 (its text is cut)")
                      .arg(describe(w))
                      .arg(w->width())
                      .arg(w->height())
                      .arg(hint.width())
                      .arg(hint.height());
    checkTree(w, problems);
  }
  for (int i = 0; i < shown.size(); ++i)
    for (int j = i + 1; j < shown.size(); ++j) {
      const QRect overlap = shown[i]->geometry().intersected(shown[j]->geometry());
      if (!overlap.isEmpty())
        problems << QString("%1 overlaps %2 by %3x%4")
                        .arg(describe(shown[i]), describe(shown[j]))
                        .arg(overlap.width())
                        .arg(overlap.height());
    }
}

void settle() {
  for (int i = 0; i < 8; ++i) {
    QCoreApplication::processEvents();
    QTest::qWait(25);
  }
}

}  // namespace

class LayoutGlTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;

 private slots:
  void initTestCase() { test::isolateSettings("LayoutGlTest"); }

  // The check finds what it looks for: a button squeezed below its text, a
  // label outside its parent, two overlapping siblings.
  void theCheckFindsClippingAndOverlap() {
    QWidget top;
    top.resize(200, 100);
    auto* button = new QPushButton("a button with a long text", &top);
    button->setGeometry(0, 0, 40, 30);
    auto* label = new QLabel("outside", &top);
    label->setGeometry(150, 80, 100, 40);
    auto* a = new QWidget(&top);
    a->setGeometry(0, 40, 60, 30);
    auto* b = new QWidget(&top);
    b->setGeometry(50, 50, 60, 30);
    top.show();
    QVERIFY(QTest::qWaitForWindowExposed(&top));
    QStringList problems;
    checkTree(&top, problems);
    const QString all = problems.join('\n');
    QVERIFY2(all.contains("QPushButton") && all.contains("below its minimum"), qPrintable(all));
    QVERIFY2(all.contains("\"outside\"") && all.contains("cut by its parent"), qPrintable(all));
    QVERIFY2(all.contains("overlaps"), qPrintable(all));
  }

  void fitsTheScreenWithoutClippingOrOverlap() {
    const QString name = qEnvironmentVariable("LOBE_LAYOUT_NAME");
    const QString expectScreen = qEnvironmentVariable("LOBE_EXPECT_SCREEN");  // device pixels
    const QString expectClass = qEnvironmentVariable("LOBE_EXPECT_LAYOUT");
    QVERIFY2(!name.isEmpty() && !expectScreen.isEmpty() && !expectClass.isEmpty(),
             "run by ctest (LOBE_LAYOUT_NAME, LOBE_EXPECT_SCREEN, LOBE_EXPECT_LAYOUT)");
    QScreen* screen = QGuiApplication::primaryScreen();
    QVERIFY(screen);
    const QSize device = screen->geometry().size() * screen->devicePixelRatio();
    QCOMPARE(QString("%1x%2").arg(device.width()).arg(device.height()), expectScreen);
    const QRect avail = screen->availableGeometry();
    qInfo("screen %dx%d device pixels, ratio %.2f, available %dx%d logical", device.width(),
          device.height(), screen->devicePixelRatio(), avail.width(), avail.height());

    const QString project = test::fitDefaultProject(tmp_.path());
    QVERIFY(!project.isEmpty());
    MainWindow::applyStudioStyle();
    MainWindow window;
    window.setAutosaveInterval(0);
    const char* classes[] = {"wide", "medium", "narrow"};
    QCOMPARE(QString(classes[int(window.currentScreenClass())]), expectClass);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QVERIFY2(window.openPath(project), qPrintable(window.lastError()));
    window.document()->setPickedTexel(13 * window.document()->width() + 18);
    settle();

    // The window, its frame included, inside the available area; its minimum
    // size too (so the user can make it fit however it was left).
    const QRect frame = window.frameGeometry();
    qInfo("window %d,%d %dx%d (frame), minimum size hint %dx%d", frame.x(), frame.y(),
          frame.width(), frame.height(), window.minimumSizeHint().width(),
          window.minimumSizeHint().height());
    QVERIFY2(avail.contains(frame), qPrintable(QString("frame %1,%2 %3x%4 outside %5x%6")
                                                   .arg(frame.x())
                                                   .arg(frame.y())
                                                   .arg(frame.width())
                                                   .arg(frame.height())
                                                   .arg(avail.width())
                                                   .arg(avail.height())));
    QVERIFY(window.minimumSizeHint().width() <= avail.width());
    QVERIFY(window.minimumSizeHint().height() <= avail.height());

    int checked = 0;
    for (const char* id : {"fit", "lobes", "errormap", "preview", "slices"}) {
      QDockWidget* dock = window.panel(id);
      QVERIFY2(dock, id);
      dock->raise();
      settle();
      QVERIFY2(dock->isVisible(), id);
      QVERIFY2(window.rect().contains(dock->geometry()), id);
      QStringList problems;
      checkTree(&window, problems);
      problems.removeDuplicates();
      QVERIFY2(problems.isEmpty(),
               qPrintable(QString("with %1 in front:\n  ").arg(id) + problems.join("\n  ")));
      ++checked;
    }
    QCOMPARE(checked, 5);
    // The state of the screenshot: the fit panel and the slices in front.
    window.panel("fit")->raise();
    window.panel("slices")->raise();
    settle();
    const QString dir = qEnvironmentVariable("LOBE_SCREENSHOT_DIR", tmp_.path());
    QDir().mkpath(dir);
    const QImage shot = window.grab().toImage();
    QCOMPARE(shot.size(), frame.size() * screen->devicePixelRatio());
    const QString path = QDir(dir).filePath("layout-" + name + ".png");
    QVERIFY2(shot.save(path), qPrintable(path));
  }
};

QTEST_MAIN(LayoutGlTest)
#include "LayoutGlTest.moc"

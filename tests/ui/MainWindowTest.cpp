// The main window's shell: docked panels and their layout in
// QSettings, panels added from outside, recent files, drag and drop, the
// shortcuts, and the lobe-studio binary's command line (--help, no display).

#include <QAction>
#include <QComboBox>
#include <QDockWidget>
#include <QLabel>
#include <QLineEdit>
#include <QMenu>
#include <QMenuBar>
#include <QMimeData>
#include <QPlainTextEdit>
#include <QProcess>
#include <QProgressBar>
#include <QPushButton>
#include <QSet>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>
#include <QUrl>

#include "UiTestUtil.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/BtfView.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

QAction* actionWithShortcut(QWidget* w, const QKeySequence& key) {
  for (QAction* a : w->findChildren<QAction*>())
    if (a->shortcuts().contains(key)) return a;
  return nullptr;
}

QString studioPath() {
  return QFileInfo(LOBE_CLI_PATH).dir().filePath("lobe-studio");
}

}  // namespace

class MainWindowTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;

 private slots:
  void initTestCase() { test::isolateSettings("MainWindowTest"); }

  void panelsAreDocked() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.show();
    for (const char* id : {"slices", "preview"}) {
      QDockWidget* d = w.panel(id);
      QVERIFY2(d, id);
      // Open (on a small screen a tab behind another one).
      QVERIFY(d->toggleViewAction()->isChecked());
      QCOMPARE(w.dockWidgetArea(d), Qt::RightDockWidgetArea);
    }
    // This platform (offscreen) has no OpenGL: the preview dock says so
    // instead of holding a GL widget that would take the window down.
    if (QGuiApplication::platformName() == "offscreen") {
      QVERIFY(!w.previewView());
      auto* message = w.panel("preview")->findChild<QLabel*>("previewUnavailable");
      QVERIFY(message);
      QVERIFY2(message->text().contains("OpenGL 4.3"), qPrintable(message->text()));
    }
    auto* extra = new QWidget;
    QDockWidget* dock = w.addPanel("extra", "Extra", extra, Qt::BottomDockWidgetArea);
    QCOMPARE(w.panel("extra"), dock);
    QCOMPARE(w.panelContent("extra"), extra);
    QCOMPARE(dock->objectName(), QString("panel.extra"));
    QMenu* view = w.menuNamed("&View");
    QMenu* panels = nullptr;
    for (QMenu* m : view->findChildren<QMenu*>())
      if (m->title() == "&Panels") panels = m;
    QVERIFY(panels);
    QVERIFY(panels->actions().contains(dock->toggleViewAction()));
    QVERIFY(panels->actions().contains(w.panel("slices")->toggleViewAction()));
  }

  void layoutIsRestored() {
    {
      MainWindow w;
      w.setAutosaveInterval(0);
      w.show();
      w.panel("preview")->hide();
      w.removeDockWidget(w.panel("slices"));
      w.addDockWidget(Qt::LeftDockWidgetArea, w.panel("slices"));
      w.panel("slices")->show();
      w.saveLayout();
    }
    MainWindow again;
    again.setAutosaveInterval(0);
    QVERIFY(again.restoreLayout());
    again.show();
    QVERIFY(!again.panel("preview")->isVisible());
    QCOMPARE(again.dockWidgetArea(again.panel("slices")), Qt::LeftDockWidgetArea);
    again.resetLayout();
    QVERIFY(again.panel("preview")->toggleViewAction()->isChecked());
    QCOMPARE(again.dockWidgetArea(again.panel("slices")), Qt::RightDockWidgetArea);
  }

  void recentFilesAndDrop() {
    MainWindow w;
    w.setAutosaveInterval(0);
    QVERIFY(w.openPath("@default"));
    QCOMPARE(w.recentFiles().value(0), QString("@default"));
    // A project saved, then dropped onto the window, opens.
    w.document()->setProject(test::randomProject(*w.document(), 3));
    const QString path = tmp_.filePath("dropped.lobe");
    QVERIFY(w.saveAs(path));
    QCOMPARE(w.recentFiles().value(0), QFileInfo(path).absoluteFilePath());
    QCOMPARE(w.recentFiles().value(1), QString("@default"));
    MainWindow target;
    target.setAutosaveInterval(0);
    target.show();
    QMimeData mime;
    mime.setUrls({QUrl::fromLocalFile(path)});
    QDragEnterEvent enter(QPoint(50, 50), Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
    QCoreApplication::sendEvent(&target, &enter);
    QVERIFY(enter.isAccepted());
    QDropEvent drop(QPointF(50, 50), Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
    QCoreApplication::sendEvent(&target, &drop);
    QVERIFY(target.document()->hasProject());
    QCOMPARE(target.document()->projectPath(), path);
    QCOMPARE(target.document()->project().params, w.document()->project().params);
    // The recent menu lists the entries and reopens them.
    QMenu* file = w.menuNamed("&File");
    QMenu* recent = nullptr;
    for (QMenu* m : file->findChildren<QMenu*>())
      if (m->title() == "Open &Recent") recent = m;
    QVERIFY(recent);
    QVERIFY(recent->actions().size() >= 2);
    QVERIFY(recent->actions()[0]->text().contains("dropped.lobe"));
    w.setSavePrompt([] { return QMessageBox::Discard; });
    target.setSavePrompt([] { return QMessageBox::Discard; });
  }

  void shortcuts() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    for (const QKeySequence& key :
         {QKeySequence("Ctrl+O"), QKeySequence("Ctrl+S"), QKeySequence("Ctrl+Shift+S"),
          QKeySequence("Ctrl+Z"), QKeySequence("Ctrl+Shift+Z"), QKeySequence("Ctrl+Q"),
          QKeySequence("1"), QKeySequence("2"), QKeySequence("3"), QKeySequence("F5")})
      QVERIFY2(actionWithShortcut(&w, key), qPrintable("no action for " + key.toString()));
    QVERIFY(w.openPath("@default"));
    w.activateWindow();
    QTest::keyClick(&w, Qt::Key_3);
    QCOMPARE(w.document()->displayMode(), DisplayMode::Difference);
    QTest::keyClick(&w, Qt::Key_1);
    QCOMPARE(w.document()->displayMode(), DisplayMode::Raw);
    const double e = w.document()->exposure();
    actionWithShortcut(&w, QKeySequence(Qt::Key_Plus))->trigger();
    QCOMPARE(w.document()->exposure(), e + 0.5);
  }

  // The small things of docs/GUI.md: the Fit menu's Pause, Resume and Cancel
  // with their keys, the shortcuts page, the A/B flip, a tooltip per beta, the
  // lobe table on a texel the edits change, a pair column that keeps its width.
  void usabilityDetails() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.openPath("@default"));
    StudioDocument* doc = w.document();
    doc->setProject(test::randomProject(*doc, 8));
    QMenu* fit = w.menuNamed("F&it");
    const struct {
      const char* text;
      QKeySequence key;
    } fitActions[] = {{"&Start Fit", QKeySequence(Qt::Key_F5)},
                      {"&Pause Fit", QKeySequence(Qt::Key_F6)},
                      {"&Resume Fit", QKeySequence(Qt::Key_F7)},
                      {"&Cancel Fit", QKeySequence(Qt::SHIFT | Qt::Key_F5)}};
    for (const auto& a : fitActions) {
      QAction* found = nullptr;
      for (QAction* x : fit->actions())
        if (x->text() == a.text) found = x;
      QVERIFY2(found, a.text);
      QCOMPARE(found->shortcut(), a.key);
    }
    // Nothing runs: only Start is enabled.
    QVERIFY(!actionWithShortcut(&w, QKeySequence(Qt::Key_F6))->isEnabled());
    QVERIFY(!actionWithShortcut(&w, QKeySequence(Qt::SHIFT | Qt::Key_F5))->isEnabled());

    // Help > Keyboard Shortcuts lists the menus' keys.
    QAction* help = actionWithShortcut(&w, QKeySequence(QKeySequence::HelpContents));
    QVERIFY(help);
    help->trigger();
    auto* table = w.findChild<QTableWidget*>("shortcutsTable");
    QVERIFY(table);
    QStringList keys;
    for (int r = 0; r < table->rowCount(); ++r) keys << table->item(r, 0)->text();
    for (const QKeySequence& k : {QKeySequence(Qt::Key_F5), QKeySequence(Qt::Key_F6),
                                  QKeySequence(Qt::Key_A), QKeySequence("Ctrl+S")})
      QVERIFY2(keys.contains(k.toString(QKeySequence::NativeText)), qPrintable(k.toString()));
    table->window()->close();

    // A flips between the measured and the fitted texture.
    QAction* flip = actionWithShortcut(&w, QKeySequence(Qt::Key_A));
    QVERIFY(flip);
    doc->setDisplayMode(DisplayMode::Raw);
    flip->trigger();
    QCOMPARE(doc->displayMode(), DisplayMode::Fitted);
    flip->trigger();
    QCOMPARE(doc->displayMode(), DisplayMode::Raw);

    // Five betas, five different tooltips.
    QSet<QString> tips;
    for (const char* name : {"betaMu", "betaXi", "betaLambda", "betaLx", "betaAlpha"}) {
      auto* edit = w.findChild<QLineEdit*>(name);
      QVERIFY2(edit, name);
      tips.insert(edit->toolTip());
    }
    QCOMPARE(int(tips.size()), 5);

    // A selection away from the picked texel: the table shows its first texel.
    doc->setPickedTexel(0);
    doc->setSelection(QRect(10, 12, 5, 5));
    auto* texel = w.findChild<QLabel*>("texelLabel");
    auto* target = w.findChild<QLabel*>("targetLabel");
    QVERIFY(texel && target);
    QCOMPARE(texel->text(), QString("(10, 12)"));
    QVERIFY2(target->text().contains("25 selected") && target->text().contains("(10, 12)"),
             qPrintable(target->text()));
    doc->setSelection({});

    // The pair column keeps its width whatever the pair's text.
    auto* column = w.findChild<QWidget*>("pairColumn");
    QVERIFY(column);
    const int width = column->width();
    const QRect canvas = w.btfView()->canvas()->geometry();
    doc->setPair(doc->sampling().lightCount() - 1, doc->sampling().viewCount() - 1);
    QCoreApplication::processEvents();
    QCOMPARE(column->width(), width);
    QCOMPARE(w.btfView()->canvas()->geometry(), canvas);
    doc->setModified(false);
  }

  // lobe-studio PATH: the input is prepared on a worker thread while the
  // window's event loop runs, with a progress bar in the status bar.
  void opensInTheBackground() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QSignalSpy done(&w, &MainWindow::openFinished);
    int ticks = 0;
    QTimer timer;
    connect(&timer, &QTimer::timeout, [&] { ++ticks; });
    timer.start(5);
    w.openPathInBackground("@default");
    // The call returned before the input was in.
    QVERIFY(w.isOpening());
    QVERIFY(!w.document()->hasInput());
    auto* bar = w.findChild<QProgressBar*>("openProgress");
    QVERIFY(bar && bar->isVisible());
    QVERIFY(done.wait(120000));
    QCOMPARE(done.front().front().toBool(), true);
    QVERIFY(ticks >= 1);
    QVERIFY(w.document()->hasInput());
    QCOMPARE(w.document()->inputSpec(), QString("@default"));
    QVERIFY(w.document()->pickedTexel() >= 0);
    QVERIFY(!bar->isVisible());
    // A bad path: the error dialog names it, and openFinished says so.
    w.openPathInBackground("@nosuchmaterial");
    QVERIFY(done.wait(60000));
    QCOMPARE(done.back().front().toBool(), false);
    QVERIFY2(w.lastError().contains("@nosuchmaterial"), qPrintable(w.lastError()));
    QCOMPARE(w.document()->inputSpec(), QString("@default"));
  }

  // File > Export runs `lobe export` on a worker thread and shows its report.
  void exportDialog() {
    MainWindow w;
    w.setAutosaveInterval(0);
    w.show();
    QVERIFY(w.openPath("@default"));
    w.document()->setProject(test::randomProject(*w.document(), 4));
    QAction* exportAction = actionWithShortcut(&w, QKeySequence("Ctrl+E"));
    QVERIFY(exportAction);
    QVERIFY(exportAction->isEnabled());
    exportAction->trigger();
    auto* dialog = w.findChild<QDialog*>("exportDialog");
    QVERIFY(dialog);
    const QString out = tmp_.filePath("export-gltf");
    dialog->findChild<QComboBox*>("exportPreset")->setCurrentText("gltf");
    dialog->findChild<QLineEdit*>("exportOutput")->setText(out);
    QPushButton* run = dialog->findChild<QPushButton*>("exportButton");
    QSignalSpy done(dialog, SIGNAL(exportFinished(bool)));
    QTest::mouseClick(run, Qt::LeftButton);
    QVERIFY(!run->isEnabled());  // the GUI thread is free while it runs
    QVERIFY(done.wait(300000));
    QCOMPARE(done.first().first().toBool(), true);
    const QString log = dialog->findChild<QPlainTextEdit*>("exportLog")->toPlainText();
    QVERIFY2(log.contains("Texture bytes") && log.contains("SE ratio"), qPrintable(log));
    QVERIFY(QFileInfo::exists(QDir(out).filePath("export_report.json")));
    QFile report(QDir(out).filePath("export_report.json"));
    QVERIFY(report.open(QIODevice::ReadOnly));
    const auto json = nlohmann::json::parse(report.readAll().toStdString());
    QCOMPARE(QString::fromStdString(json.at("preset").get<std::string>()), QString("gltf"));
    for (const auto& f : json.at("files"))
      QVERIFY2(QFileInfo::exists(QDir(out).filePath(QString::fromStdString(f.get<std::string>()))),
               f.get<std::string>().c_str());
    QVERIFY(log.contains(
        QLocale().formattedDataSize(qint64(json.at("bytes_after").get<std::size_t>()))));
    // A bad scene profile is reported, naming the file.
    const QString badProfile = tmp_.filePath("bad-profile.json");
    QFile bad(badProfile);
    QVERIFY(bad.open(QIODevice::WriteOnly));
    bad.write("{\"frobnicate\": 1}");
    bad.close();
    dialog->findChild<QLineEdit*>("exportScene")->setText(badProfile);
    done.clear();
    QTest::mouseClick(run, Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(done.size() == 1, 60000);
    QCOMPARE(done.first().first().toBool(), false);
    const QString failure = dialog->findChild<QPlainTextEdit*>("exportLog")->toPlainText();
    QVERIFY2(failure.contains(badProfile), qPrintable(failure));
    w.setSavePrompt([] { return QMessageBox::Discard; });
  }

  void commandLine() {
    QVERIFY2(QFileInfo::exists(studioPath()), qPrintable(studioPath()));
    QProcess help;
    help.start(studioPath(), {"--help"});
    QVERIFY(help.waitForFinished(30000));
    QCOMPARE(help.exitCode(), 0);
    const QString usage = QString::fromLocal8Bit(help.readAllStandardOutput());
    QVERIFY2(usage.contains("usage: lobe-studio [PATH]") && usage.contains("@default"),
             qPrintable(usage));
    // No display: one line saying so and how to run the CLI; exit 1.
    QProcess headless;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.remove("DISPLAY");
    env.remove("WAYLAND_DISPLAY");
    env.remove("QT_QPA_PLATFORM");
    headless.setProcessEnvironment(env);
    headless.start(studioPath(), {"@default"});
    QVERIFY(headless.waitForFinished(30000));
    QCOMPARE(headless.exitCode(), 1);
    const QString line = QString::fromLocal8Bit(headless.readAllStandardError()).trimmed();
    QVERIFY2(!line.contains('\n') && line.contains("no display") &&
                 line.contains("lobe fit @default -o default.lobe"),
             qPrintable(line));
    // Bad usage: exit 2.
    QProcess bad;
    bad.start(studioPath(), {"--frobnicate"});
    QVERIFY(bad.waitForFinished(30000));
    QCOMPARE(bad.exitCode(), 2);
  }
};

QTEST_MAIN(MainWindowTest)
#include "MainWindowTest.moc"

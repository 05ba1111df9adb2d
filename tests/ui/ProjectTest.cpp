// Project files through the main window: save and reopen give
// an identical project (parameters bit for bit, every level, settings, input,
// report, history), for a real fit made by the CLI and for known parameters;
// autosave writes a loadable project atomically and a crashed session offers
// it back; quitting with unsaved changes asks; errors name the file.

#include <QFile>
#include <QTemporaryDir>
#include <QTest>
#include <cstring>

#include "UiTestUtil.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

bool bitIdentical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void compareProjects(const Project& a, const Project& b) {
  QCOMPARE(QString::fromStdString(b.input), QString::fromStdString(a.input));
  QCOMPARE(b.width, a.width);
  QCOMPARE(b.height, a.height);
  QCOMPARE(b.settings.lobes, a.settings.lobes);
  QCOMPARE(b.settings.variates, a.settings.variates);
  QCOMPARE(int(b.settings.parameterization), int(a.settings.parameterization));
  QCOMPARE(b.settings.seed, a.settings.seed);
  QVERIFY(bitIdentical(a.params, b.params));
  QCOMPARE(b.levels.size(), a.levels.size());
  for (std::size_t i = 0; i < a.levels.size(); ++i) {
    QCOMPARE(b.levels[i].width, a.levels[i].width);
    QCOMPARE(b.levels[i].height, a.levels[i].height);
    QVERIFY(bitIdentical(a.levels[i].params, b.levels[i].params));
  }
  QCOMPARE(QString::fromStdString(b.hierarchy.dump()), QString::fromStdString(a.hierarchy.dump()));
  QCOMPARE(QString::fromStdString(b.report.dump()), QString::fromStdString(a.report.dump()));
  QCOMPARE(QString::fromStdString(b.history.dump()), QString::fromStdString(a.history.dump()));
}

}  // namespace

class ProjectTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;

 private slots:
  void initTestCase() { test::isolateSettings("ProjectTest"); }

  // A real `lobe fit` project: open it, Save As, reopen in a new window.
  void realFitSaveReopenIdentical() {
    const QString fitted = test::fitDefaultProject(tmp_.path());
    QVERIFY(!fitted.isEmpty());
    const Project original = loadProject(fitted.toStdString());
    QVERIFY(!original.levels.empty());
    const QString copy = tmp_.filePath("copy.lobe");
    {
      MainWindow w;
      w.setAutosaveInterval(0);
      QVERIFY2(w.openPath(fitted), qPrintable(w.lastError()));
      QVERIFY(!w.document()->isModified());
      QVERIFY2(w.saveAs(copy), qPrintable(w.lastError()));
      QCOMPARE(w.document()->projectPath(), copy);
      QVERIFY(w.recentFiles().contains(QFileInfo(copy).absoluteFilePath()));
    }
    MainWindow reopened;
    reopened.setAutosaveInterval(0);
    QVERIFY2(reopened.openPath(copy), qPrintable(reopened.lastError()));
    compareProjects(original, reopened.document()->project());
    compareProjects(original, loadProject(copy.toStdString()));
    QVERIFY(!QFile::exists(copy + ".tmp"));  // the atomic write left nothing behind
  }

  // Known parameters (two levels, a report and a history) set in the document.
  void editedProjectSaveReopenIdentical() {
    MainWindow w;
    w.setAutosaveInterval(0);
    QVERIFY(w.openPath("@default"));
    const Project truth = test::randomProject(*w.document(), 11);
    w.document()->setProject(truth);
    QVERIFY(w.document()->isModified());
    const QString path = tmp_.filePath("known.lobe");
    QVERIFY2(w.saveAs(path), qPrintable(w.lastError()));
    QVERIFY(!w.document()->isModified());
    MainWindow reopened;
    reopened.setAutosaveInterval(0);
    QVERIFY(reopened.openPath(path));
    compareProjects(truth, reopened.document()->project());
    // Saving over an existing file replaces it.
    Project changed = truth;
    changed.params[5] = 0.125;
    w.document()->setProject(changed);
    QVERIFY(w.saveAs(path));
    QCOMPARE(loadProject(path.toStdString()).params[5], 0.125);
  }

  void autosaveAndRecovery() {
    QFile::remove(MainWindow::autosavePath());
    QFile::remove(MainWindow::cleanExitMarkerPath());
    Project truth;
    {
      MainWindow crashed;
      crashed.setAutosaveInterval(0);
      MainWindow::markSessionStarted();
      QVERIFY(crashed.openPath("@default"));
      QVERIFY(!crashed.autosaveNow());  // nothing to save yet
      truth = test::randomProject(*crashed.document(), 12);
      crashed.document()->setProject(truth);
      QVERIFY(crashed.autosaveNow());
      QVERIFY(QFile::exists(MainWindow::autosavePath()));
      compareProjects(truth, loadProject(MainWindow::autosavePath().toStdString()));
      QVERIFY(crashed.document()->isModified());  // an autosave is not a save
      // No close: the window is destroyed as in a crash (no clean-exit marker).
    }
    QVERIFY(!QFile::exists(MainWindow::cleanExitMarkerPath()));
    MainWindow next;
    next.setAutosaveInterval(0);
    int asked = 0;
    next.setRecoveryPrompt([&](const QString& file) {
      ++asked;
      return file == MainWindow::autosavePath();
    });
    QVERIFY(next.offerRecovery());
    QCOMPARE(asked, 1);
    compareProjects(truth, next.document()->project());
    QVERIFY(next.document()->isModified());
    // A clean close (changes discarded) leaves the marker and removes the autosave.
    next.setSavePrompt([] { return QMessageBox::Discard; });
    next.show();
    QVERIFY(next.close());
    QVERIFY(QFile::exists(MainWindow::cleanExitMarkerPath()));
    QVERIFY(!QFile::exists(MainWindow::autosavePath()));
    MainWindow after;
    after.setRecoveryPrompt([&](const QString&) {
      ++asked;
      return true;
    });
    QVERIFY(!after.offerRecovery());
    QCOMPARE(asked, 1);
  }

  void quitAsksWithUnsavedChanges() {
    MainWindow w;
    w.setAutosaveInterval(0);
    QVERIFY(w.openPath("@default"));
    w.document()->setProject(test::randomProject(*w.document(), 13));
    int asked = 0;
    w.setSavePrompt([&] {
      ++asked;
      return QMessageBox::Cancel;
    });
    w.show();
    QVERIFY(!w.close());
    QCOMPARE(asked, 1);
    QVERIFY(w.isVisible());
    // Save: with a path already set, it saves there and closes.
    const QString path = tmp_.filePath("quit.lobe");
    QVERIFY(w.saveAs(path));
    w.document()->setModified(true);
    w.setSavePrompt([&] {
      ++asked;
      return QMessageBox::Save;
    });
    QVERIFY(w.close());
    QCOMPARE(asked, 2);
    QVERIFY(!w.document()->isModified());
  }

  void errorsNameTheFile() {
    MainWindow w;
    w.setAutosaveInterval(0);
    QVERIFY(w.openPath("@default"));
    const QString missing = tmp_.filePath("no/such/file.btf");
    QVERIFY(!w.openPath(missing));
    QVERIFY2(w.lastError().contains(missing), qPrintable(w.lastError()));
    const QString corrupt = tmp_.filePath("corrupt.lobe");
    QFile f(corrupt);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("this is not a project");
    f.close();
    QVERIFY(!w.openPath(corrupt));
    QVERIFY2(w.lastError().contains(corrupt), qPrintable(w.lastError()));
    QVERIFY(!w.openPath("@nosuchmaterial"));
    QVERIFY2(w.lastError().contains("@nosuchmaterial"), qPrintable(w.lastError()));
    // The document is as before each failure.
    QCOMPARE(w.document()->inputSpec(), QString("@default"));
    QVERIFY(!w.document()->hasProject());
    // Saving where it cannot: the message names the path.
    w.document()->setProject(test::randomProject(*w.document(), 14));
    const QString bad = tmp_.filePath("no/such/dir/p.lobe");
    QVERIFY(!w.saveAs(bad));
    QVERIFY2(w.lastError().contains(bad), qPrintable(w.lastError()));
    w.setSavePrompt([] { return QMessageBox::Discard; });
  }
};

QTEST_MAIN(ProjectTest)
#include "ProjectTest.moc"

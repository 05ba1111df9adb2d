// Project files through the main window: save and reopen give
// an identical project (parameters bit for bit, every level, settings, input,
// report, history), for a real fit made by the CLI and for known parameters;
// autosave writes a loadable project atomically and a crashed session offers
// it back; quitting with unsaved changes asks; errors name the file.

#include <QFile>
#include <QTemporaryDir>
#include <QTest>
#include <cstring>

#include <QLabel>
#include "UiTestUtil.h"
#include "fit/FitChartView.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/ErrorMapView.h"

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
  QVERIFY(bitIdentical(a.errorMap, b.errorMap));
}

// The error map dock shows the project's E_err, the chart its trace, and the
// fit panel its SE ratio.
void checkResultsShown(MainWindow& w, const Project& p) {
  auto* map = w.findChild<ErrorMapView*>();
  QVERIFY(map);
  QCOMPARE(map->mapWidth(), p.width);
  QCOMPARE(map->mapHeight(), p.height);
  QVERIFY(!map->isStale());
  for (std::size_t t = 0; t < p.errorMap.size(); ++t)
    QCOMPARE(map->errors()[qsizetype(t)], float(p.errorMap[t]));
  auto* chart = w.findChild<FitChartView*>("chart");
  QVERIFY(chart);
  QCOMPARE(chart->runCount(), 1);
  QCOMPARE(chart->pointCount(1001), int(p.report.at("trace").size()));
  QVERIFY(chart->levelStarts(1001).size() >= 1);
  auto* status = w.findChild<QLabel*>("status");
  QVERIFY(status);
  QVERIFY2(status->text().contains(
               QString::number(p.report.at("se_ratio_percent").get<double>(), 'f', 4)),
           qPrintable(status->text()));
}

}  // namespace

class ProjectTest : public QObject {
  Q_OBJECT

  QTemporaryDir tmp_;
  QString fitted_;  // the CLI's project of realFitSaveReopenIdentical

 private slots:
  void initTestCase() { test::isolateSettings("ProjectTest"); }

  // A real `lobe fit` project: open it, Save As, reopen in a new window.
  void realFitSaveReopenIdentical() {
    const QString fitted = test::fitDefaultProject(tmp_.path());
    QVERIFY(!fitted.isEmpty());
    fitted_ = fitted;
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

  // A project keeps its results and the view: the error map and the trace of
  // its fit, its SE ratio, and the picked texel, selection, pair, display mode,
  // exposure, gamma, gain and camera, as they were when it was saved.
  void resultsAndViewStateComeBack() {
    QVERIFY(!fitted_.isEmpty());
    const Project cli = loadProject(fitted_.toStdString());
    // What `lobe fit` writes: the finest level's E_err and the trace, no view.
    QCOMPARE(qsizetype(cli.errorMap.size()), qsizetype(cli.width) * cli.height);
    QVERIFY(cli.report.at("trace").size() >= 3);
    QVERIFY(cli.studio.empty());
    const QString saved = tmp_.filePath("with-view.lobe");
    const std::vector<float> camera = {0.5f, 1.0f, 2.5f, 0.0f, 0.1f, 0.0f, 0.0f, 1.0f, 0.0f, 35.0f};
    {
      MainWindow w;
      w.setAutosaveInterval(0);
      QVERIFY2(w.openPath(fitted_), qPrintable(w.lastError()));
      checkResultsShown(w, cli);
      StudioDocument* doc = w.document();
      doc->setPickedTexel(37);
      doc->setSelection(QRect(2, 3, 4, 5));
      doc->setPair(5, 9);
      doc->setDisplayMode(DisplayMode::Difference);
      doc->setExposure(1.5);
      doc->setGamma(2.0);
      doc->setDifferenceGain(8.0);
      doc->setCameraState(camera);
      QVERIFY2(w.saveAs(saved), qPrintable(w.lastError()));
    }
    MainWindow reopened;
    reopened.setAutosaveInterval(0);
    QVERIFY2(reopened.openPath(saved), qPrintable(reopened.lastError()));
    checkResultsShown(reopened, cli);
    const StudioDocument* doc = reopened.document();
    QCOMPARE(doc->pickedTexel(), 37);
    QCOMPARE(doc->selection(), QRect(2, 3, 4, 5));
    QCOMPARE(doc->lightIndex(), 5);
    QCOMPARE(doc->viewIndex(), 9);
    QCOMPARE(int(doc->displayMode()), int(DisplayMode::Difference));
    QCOMPARE(doc->exposure(), 1.5);
    QCOMPARE(doc->gamma(), 2.0);
    QCOMPARE(doc->differenceGain(), 8.0);
    QVERIFY(doc->cameraState() == camera);
    // The saved view is the project's; its parameters are the CLI's, bit for bit.
    compareProjects(cli, doc->project());
  }

  // A project of an earlier version (no view, no error map) opens as before.
  void projectWithoutResultsOpens() {
    MainWindow w;
    w.setAutosaveInterval(0);
    QVERIFY(w.openPath("@default"));
    const Project old = test::randomProject(*w.document(), 21);
    const QString path = tmp_.filePath("old.lobe");
    saveProject(path.toStdString(), old);
    MainWindow reopened;
    reopened.setAutosaveInterval(0);
    QVERIFY2(reopened.openPath(path), qPrintable(reopened.lastError()));
    QVERIFY(reopened.document()->project().errorMap.empty());
    auto* map = reopened.findChild<ErrorMapView*>();
    QVERIFY(map);
    QCOMPARE(map->mapWidth(), 0);
    compareProjects(old, reopened.document()->project());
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

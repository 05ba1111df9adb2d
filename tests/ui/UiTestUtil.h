#pragma once
// Helpers shared by the ui tests: an isolated settings/app-data sandbox, a
// fitted @default project made by the real CLI, and a random project (known
// parameters) for checks against core's own evaluation.

#include <QApplication>
#include <QCoreApplication>
#include <QDir>
#include <QProcess>
#include <QSettings>
#include <QStandardPaths>
#include <QString>
#include <QTest>
#include <random>

#include "lobe/project/Project.h"
#include "lobe/ui/StudioDocument.h"

namespace lobe::ui::test {

// Settings and AppDataLocation under ~/.qttest (QStandardPaths' test mode),
// emptied, so tests never touch a user's files or each other's.
inline void isolateSettings(const QString& name) {
  QStandardPaths::setTestModeEnabled(true);
  QCoreApplication::setOrganizationName("LobeStudioTest");
  QCoreApplication::setApplicationName(name);
  QSettings().clear();
  QDir(QStandardPaths::writableLocation(QStandardPaths::AppDataLocation)).removeRecursively();
}

// `lobe fit @default -o DIR/default.lobe`: a real fit (about 40 s on two cores).
// LOBE_TEST_PROJECT names an existing one to reuse instead (iterating locally).
// Lets queued paints and timers run (about 0.3 s).
inline void settle() {
  for (int i = 0; i < 10; ++i) {
    QCoreApplication::processEvents();
    QTest::qWait(30);
  }
}

// Where a screenshot test writes: $LOBE_SCREENSHOT_DIR (docs/screenshots when making
// the docs), else `fallback`; made if missing.
inline QString screenshotDir(const QString& fallback) {
  const QString dir = qEnvironmentVariable("LOBE_SCREENSHOT_DIR", fallback);
  QDir().mkpath(dir);
  return dir;
}

inline QString fitDefaultProject(const QString& dir) {
  const QByteArray reuse = qgetenv("LOBE_TEST_PROJECT");
  if (!reuse.isEmpty()) return QString::fromLocal8Bit(reuse);
  const QString out = QDir(dir).filePath("default.lobe");
  QProcess fit;
  fit.setProcessChannelMode(QProcess::MergedChannels);
  fit.start(LOBE_CLI_PATH, {"fit", "@default", "-o", out});
  // No limit of its own: the test's ctest timeout (longer in a sanitizer build) is it.
  if (!fit.waitForFinished(-1) || fit.exitCode() != 0) {
    qWarning("lobe fit failed: %s", fit.readAll().constData());
    return {};
  }
  return out;
}

// A project over the document's input with uniformly random parameters in
// ranges the model accepts (mu in [0, 0.5], unnormalised centres, lambda in
// [1, 30], alpha in [0, 1]); two levels so the levels are checked too.
inline Project randomProject(const StudioDocument& doc, unsigned seed) {
  Project p;
  p.input = doc.inputSpec().toStdString();
  p.width = doc.width();
  p.height = doc.height();
  const ParameterLayout L = p.settings.layout();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto texelParams = [&](std::vector<double>& out, int texels) {
    out.resize(std::size_t(texels) * L.size());
    for (int t = 0; t < texels; ++t) {
      double* x = out.data() + std::size_t(t) * L.size();
      for (int j = 0; j < L.J; ++j) {
        for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = 0.5 * u(rng);
        for (int n = 0; n < L.Np; ++n) {
          x[L.xi(j, n)] = u(rng) - 0.5;
          x[L.xi(j, n) + 1] = u(rng) - 0.5;
          x[L.xi(j, n) + 2] = 0.2 + u(rng);
          x[L.lambda(j, n)] = 1.0 + 29.0 * u(rng);
        }
      }
      for (int n = 0; n < L.Np; ++n)
        for (int i = 0; i < 2; ++i) x[L.alpha(n, i)] = u(rng);
    }
  };
  texelParams(p.params, p.width * p.height);
  ProjectLevel coarse;
  coarse.width = (p.width + 1) / 2;
  coarse.height = (p.height + 1) / 2;
  texelParams(coarse.params, coarse.width * coarse.height);
  p.levels.push_back(std::move(coarse));
  p.report = {{"se_ratio_percent", 1.5}, {"note", "random test project"}};
  p.history = nlohmann::json::array({{{"edit", "test"}, {"texels", {1, 2, 3}}}});
  return p;
}

}  // namespace lobe::ui::test

// lobe-studio: the Qt6 desktop application (ui/). A thin main (README.md, "Layout"):
//
//   lobe-studio [PATH]
//
// PATH is a project (.lobe) or any INPUT the CLI takes (@default,
// @MATERIAL[:SIZE], an image folder, a .btf or .lbtf). Without a display it
// says so and points at the headless CLI.

#include <QApplication>
#include <QElapsedTimer>
#include <QMessageBox>
#include <QSurfaceFormat>
#include <QTimer>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>

#include "Probe.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/views/PreviewView.h"

namespace {

const char* kUsage =
    "usage: lobe-studio [PATH]\n"
    "\n"
    "Lobe Studio: fit, inspect and edit BTFs with spherical-Gaussian lobes.\n"
    "\n"
    "  PATH   a project (.lobe) or any INPUT the `lobe` CLI takes: @default,\n"
    "         @MATERIAL[:SIZE], an image folder (UBO2003, UTIA, ATRIUM), a Bonn\n"
    "         .btf or a .lbtf store\n"
    "\n"
    "options:\n"
    "  -h, --help      show this help and exit\n"
    "  --version       show the version and exit\n"
    "  --no-recovery   do not offer to recover an autosaved project\n"
    "  --probe         measure start-to-first-paint and view-mode switches on PATH\n"
    "                  (default @default), print them as JSON and quit\n"
    "\n"
    "Qt's own options (-platform, -style, ...) are accepted too.\n";

bool hasDisplay() {
  const auto set = [](const char* name) {
    const char* v = std::getenv(name);
    return v && *v;
  };
  return set("QT_QPA_PLATFORM") || set("DISPLAY") || set("WAYLAND_DISPLAY");
}

// The last line of defence (the app never crashes): an exception escaping an
// event handler becomes an error dialog instead of std::terminate.
class StudioApplication : public QApplication {
 public:
  using QApplication::QApplication;
  bool notify(QObject* receiver, QEvent* event) override {
    try {
      return QApplication::notify(receiver, event);
    } catch (const std::exception& e) {
      report(QString::fromUtf8(e.what()));
    } catch (...) {
      report(QStringLiteral("an unknown error"));
    }
    return false;
  }

 private:
  void report(const QString& what) {
    std::fprintf(stderr, "lobe-studio: %s\n", what.toLocal8Bit().constData());
    for (QWidget* w : topLevelWidgets())
      if (auto* window = qobject_cast<lobe::ui::MainWindow*>(w)) {
        window->showError(QObject::tr("Unexpected error"), what);
        return;
      }
  }
};

}  // namespace

int main(int argc, char** argv) {
  QElapsedTimer sinceStart;
  sinceStart.start();
  bool recovery = true, probe = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (!std::strcmp(argv[i], "--version")) {
      std::printf("lobe-studio %s\n", LOBE_VERSION);
      return 0;
    }
    if (!std::strcmp(argv[i], "--no-recovery")) recovery = false;
    if (!std::strcmp(argv[i], "--probe")) {
      probe = true;
      recovery = false;
    }
  }
  if (!hasDisplay()) {
    std::fputs(
        "lobe-studio: no display (neither DISPLAY nor WAYLAND_DISPLAY is set); for headless "
        "work use the CLI, e.g. `lobe fit @default -o default.lobe`\n",
        stderr);
    return 1;
  }

  // One format for every context (the preview's QOpenGLWidget shares with the
  // window's compositor), so ask for the 4.3 core profile up front.
  QSurfaceFormat::setDefaultFormat(lobe::ui::PreviewView::requiredFormat());
  QApplication::setAttribute(Qt::AA_ShareOpenGLContexts);
  StudioApplication app(argc, argv);
  QApplication::setOrganizationName("LobeStudio");
  QApplication::setOrganizationDomain("lobestudio.org");
  QApplication::setApplicationName("lobe-studio");
  QApplication::setApplicationDisplayName("Lobe Studio");
  QApplication::setApplicationVersion(LOBE_VERSION);
  QApplication::setDesktopFileName("org.lobestudio.LobeStudio");
  lobe::ui::MainWindow::applyStudioStyle();

  // Qt has taken its own options out of argv; what is left is ours.
  const QStringList args = QApplication::arguments();
  QString target;
  for (int i = 1; i < args.size(); ++i) {
    if (args[i].startsWith("--") || (args[i].startsWith('-') && args[i].size() > 1)) {
      if (args[i] != "--no-recovery" && args[i] != "--probe") {
        std::fprintf(stderr, "lobe-studio: unknown option '%s' (see --help)\n",
                     qPrintable(args[i]));
        return 2;
      }
      continue;
    }
    if (!target.isEmpty()) {
      std::fprintf(stderr, "lobe-studio: one PATH at most, got '%s' and '%s'\n", qPrintable(target),
                   qPrintable(args[i]));
      return 2;
    }
    target = args[i];
  }

  lobe::ui::MainWindow window;
  if (probe) {
    window.setAutosaveInterval(0);
    lobe::studio::startProbe(window, target.isEmpty() ? "@default" : target, sinceStart);
    window.show();
    return app.exec();
  }
  window.restoreLayout();
  window.show();
  const bool wasRecoverable = recovery;
  // The window paints first; the input is prepared in the background.
  QTimer::singleShot(0, &window, [&window, target, wasRecoverable] {
    const bool recovered = wasRecoverable && window.offerRecovery();
    lobe::ui::MainWindow::markSessionStarted();
    if (!target.isEmpty() && !recovered) window.openPathInBackground(target);
  });
  return app.exec();
}

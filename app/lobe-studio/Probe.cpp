#include "Probe.h"

#include <QAction>
#include <QApplication>
#include <QTimer>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/BtfView.h"

namespace lobe::studio {

namespace {

// Notes the time of the first paint of the watched widget after arm().
class PaintWatch : public QObject {
 public:
  explicit PaintWatch(QElapsedTimer clock) : clock_(clock) {}
  void arm() { seenMs_ = -1; }
  double seenMs() const { return seenMs_; }

 protected:
  bool eventFilter(QObject* o, QEvent* e) override {
    if (e->type() == QEvent::Paint && seenMs_ < 0) seenMs_ = double(clock_.nsecsElapsed()) * 1e-6;
    return QObject::eventFilter(o, e);
  }

 private:
  QElapsedTimer clock_;
  double seenMs_ = -1;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void measureSwitches(lobe::ui::MainWindow& window, QElapsedTimer clock, double firstPaintMs,
                     double readyMs) {
  const Qt::Key keys[] = {Qt::Key_2, Qt::Key_3, Qt::Key_4, Qt::Key_1};
  std::vector<double> ms;
  auto* watch = new PaintWatch(clock);
  window.btfView()->canvas()->installEventFilter(watch);
  for (int i = 0; i < 12; ++i) {
    // Settle first, so each switch is timed from an idle window.
    for (int k = 0; k < 5; ++k) QCoreApplication::processEvents();
    watch->arm();
    const double t0 = double(clock.nsecsElapsed()) * 1e-6;
    // The action the key triggers (View > Raw / Fitted / Difference / Error).
    for (QAction* a : window.findChildren<QAction*>())
      if (a->shortcut() == QKeySequence(keys[i % 4])) {
        a->trigger();
        break;
      }
    // Until the BTF view has painted and nothing is pending (the other views'
    // paints are posted with it).
    while (watch->seenMs() < 0 && double(clock.nsecsElapsed()) * 1e-6 - t0 < 10000)
      QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    QCoreApplication::processEvents();
    ms.push_back(double(clock.nsecsElapsed()) * 1e-6 - t0);
  }
  std::string all;
  for (double v : ms) {
    char one[32];
    std::snprintf(one, sizeof one, "%s%.1f", all.empty() ? "" : ", ", v);
    all += one;
  }
  std::printf(
      "{\"first_paint_ms\": %.1f, \"input_ready_ms\": %.1f, \"mode_switch_ms\": {\"median\": "
      "%.1f, \"max\": %.1f, \"count\": %zu, \"each\": [%s]}, \"mode\": %d}\n",
      firstPaintMs, readyMs, median(ms), *std::max_element(ms.begin(), ms.end()), ms.size(),
      all.c_str(), int(window.document()->displayMode()));
  std::fflush(stdout);
  window.document()->setModified(false);
  QTimer::singleShot(0, qApp, &QApplication::quit);
}

}  // namespace

void startProbe(lobe::ui::MainWindow& window, const QString& target, QElapsedTimer clock) {
  auto* first = new PaintWatch(clock);
  window.installEventFilter(first);
  first->setParent(&window);
  QObject::connect(
      &window, &lobe::ui::MainWindow::openFinished, &window, [&window, clock, first](bool ok) {
        const double ready = double(clock.nsecsElapsed()) * 1e-6;
        if (!ok) {
          std::fprintf(stderr, "lobe-studio --probe: %s\n", qPrintable(window.lastError()));
          QCoreApplication::exit(1);
          return;
        }
        measureSwitches(window, clock, first->seenMs(), ready);
      });
  QTimer::singleShot(0, &window, [&window, target] { window.openPathInBackground(target); });
}

}  // namespace lobe::studio

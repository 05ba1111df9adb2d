#pragma once
// Helpers shared by the fit and lobe editor tests: a small input, a project
// made of known parameters, and independent evaluations of Eq. (8) and (10).

#include <QComboBox>
#include <QElapsedTimer>
#include <QObject>
#include <QSlider>
#include <QSpinBox>
#include <QStyle>
#include <QStyleOptionSlider>
#include <QTimer>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <vector>

#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/FitPanel.h"

namespace lobe::test {

// A project over the document's input with hand-made parameters: lobe j has
// mu = 0.15 (j + 1), centres tilted by 15 + 25 j degrees, lambda = 4 + 3 j,
// and the alphas are the halfway vector, the light and the view in turn.
inline Project handMadeProject(const ui::StudioDocument& doc, int J, int Np) {
  Project p;
  p.input = doc.inputSpec().toStdString();
  p.settings.lobes = J;
  p.settings.variates = Np;
  p.width = doc.width();
  p.height = doc.height();
  const ParameterLayout L = p.settings.layout();
  const int T = doc.width() * doc.height();
  p.params.assign(std::size_t(T) * std::size_t(L.size()), 0.0);
  const double alphas[3][2] = {{1, 1}, {1, 0}, {0, 1}};
  for (int t = 0; t < T; ++t) {
    double* x = p.params.data() + std::size_t(t) * std::size_t(L.size());
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = 0.15 * (j + 1) * (1.0 + 0.1 * c);
      for (int n = 0; n < Np; ++n) {
        const double theta = (15.0 + 25.0 * j) * M_PI / 180.0;
        const double phi = (40.0 * n + 10.0 * (t % 7)) * M_PI / 180.0;
        x[L.xi(j, n) + 0] = std::sin(theta) * std::cos(phi);
        x[L.xi(j, n) + 1] = std::sin(theta) * std::sin(phi);
        x[L.xi(j, n) + 2] = std::cos(theta);
        x[L.lambda(j, n)] = 4.0 + 3.0 * j;
      }
    }
    for (int n = 0; n < Np; ++n)
      for (int i = 0; i < 2; ++i) x[L.alpha(n, i)] = alphas[n % 3][i];
  }
  return p;
}

// Where a slider's handle is drawn, for a real mouse drag of it.
inline QPoint sliderHandleCentre(QSlider* s) {
  QStyleOptionSlider opt;
  opt.initFrom(s);
  opt.orientation = s->orientation();
  opt.minimum = s->minimum();
  opt.maximum = s->maximum();
  opt.sliderPosition = s->sliderPosition();
  opt.sliderValue = s->value();
  return s->style()->subControlRect(QStyle::CC_Slider, &opt, QStyle::SC_SliderHandle, s).center();
}

// E_err of Eq. (10) of one texel at parameters x, by the scalar reference.
inline double texelError(const ui::StudioDocument& doc, int texel, const std::vector<double>& x) {
  const std::vector<float> rho = doc.rawAbrdf(texel);
  return model::objective(doc.layout(), x.data(), doc.sampling(), rho.data(), nullptr);
}

// rho^ of Eq. (8)/(11) at every pair, K x 3, by the scalar reference.
inline std::vector<float> reconstruction(const ui::StudioDocument& doc,
                                         const std::vector<double>& x) {
  const Sampling& S = doc.sampling();
  std::vector<float> out(std::size_t(S.pairCount()) * 3);
  for (int k = 0; k < S.pairCount(); ++k) {
    const Eigen::Vector3d v = model::evaluate(doc.layout(), x.data(), S.light(k).w, S.view(k).w);
    for (int c = 0; c < 3; ++c) out[std::size_t(k) * 3 + c] = float(v[c]);
  }
  return out;
}

// The smallest fit (J = 1, Np = 1) on the chosen backend, set through the
// panel's own widgets.
inline void chooseSmallestFit(ui::FitPanel& panel, const char* backendName) {
  panel.findChild<QSpinBox*>("lobes")->setValue(1);
  panel.findChild<QSpinBox*>("variates")->setValue(1);
  auto* backend = panel.findChild<QComboBox*>("backend");
  backend->setCurrentIndex(backend->findData(backendName));
}

// The SE ratio (Eq. (21)) of the project's parameters as stored (half floats),
// recomputed by the scalar reference over every texel of the document.
inline double storedSeRatioPercent(const ui::StudioDocument& doc, const Project& p) {
  const std::vector<double> stored = quantiseToHalf(doc.layout(), p.params);
  const int n = doc.layout().size();
  double num = 0.0, den = 0.0;
  for (int t = 0; t < doc.width() * doc.height(); ++t) {
    const std::vector<double> x(stored.begin() + t * n, stored.begin() + (t + 1) * n);
    const std::vector<float> fit = reconstruction(doc, x), raw = doc.rawAbrdf(t);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const double w = doc.sampling().weight(int(i / 3));
      num += w * (double(raw[i]) - fit[i]) * (double(raw[i]) - fit[i]);
      den += w * double(raw[i]) * raw[i];
    }
  }
  return 100.0 * num / den;
}

// The longest stall a fit may cause: 100 ms, 500 ms in the sanitizer build
// (tests/ui/CMakeLists.txt). Either is far below a fit run on the GUI thread.
inline constexpr double kStallBoundMs = LOBE_UI_STALL_BOUND_MS;

// Measures the longest gap between ticks of a 5 ms timer: how long the event
// loop was kept from running (a stall). The time the GUI thread spent waiting
// for a CPU in the run queue (schedstat's run_delay) is taken out: on a loaded
// machine (a sanitizer build beside a CI build on 2 cores) the scheduler alone
// keeps a ready thread off the CPU for over 100 ms. What remains is the time the
// thread ran or was blocked, which is our code. Also reported: the wall gap and
// the CPU time the GUI thread itself used in the longest gap.
class StallProbe : public QObject {
 public:
  StallProbe() {
    timer_.setInterval(5);
    timer_.setTimerType(Qt::PreciseTimer);
    QObject::connect(&timer_, &QTimer::timeout, this, [this] {
      const qint64 now = clock_.nsecsElapsed();
      const double cpu = threadCpuMs(), queued = runQueueMs();
      const double wall = double(now - last_) / 1e6;
      const double gap = std::max(0.0, wall - (queued - lastQueued_));
      if (gap > maxGapMs_) {
        maxGapMs_ = gap;
        maxGapWallMs_ = wall;
        maxGapCpuMs_ = cpu - lastCpu_;
        maxGapEndMs_ = double(now) / 1e6;
      }
      last_ = now;
      lastCpu_ = cpu;
      lastQueued_ = queued;
      ++ticks_;
    });
  }
  void start() {
    clock_.start();
    last_ = 0;
    lastCpu_ = threadCpuMs();
    lastQueued_ = runQueueMs();
    maxGapMs_ = maxGapWallMs_ = maxGapCpuMs_ = 0.0;
    ticks_ = 0;
    timer_.start();
  }
  void stop() { timer_.stop(); }
  double maxGapMs() const { return maxGapMs_; }  // without the run-queue wait
  double maxGapWallMs() const { return maxGapWallMs_; }
  double maxGapCpuMs() const { return maxGapCpuMs_; }
  double maxGapEndMs() const { return maxGapEndMs_; }  // when it ended, since start()
  int ticks() const { return ticks_; }

 private:
  static double threadCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) / 1e6;
  }
  // The calling thread's total wait in the run queue (the second field of
  // /proc/thread-self/schedstat, in ns); 0 where the kernel has no schedstat,
  // which leaves the wall gap.
  static double runQueueMs() {
    std::ifstream in("/proc/thread-self/schedstat");
    unsigned long long running = 0, waiting = 0;
    if (!(in >> running >> waiting)) return 0.0;
    return double(waiting) / 1e6;
  }
  QTimer timer_;
  QElapsedTimer clock_;
  qint64 last_ = 0;
  double lastCpu_ = 0.0, lastQueued_ = 0.0, maxGapMs_ = 0.0, maxGapWallMs_ = 0.0,
         maxGapCpuMs_ = 0.0, maxGapEndMs_ = 0.0;
  int ticks_ = 0;
};

}  // namespace lobe::test

#include "lobe/fit/HierarchicalFitter.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <numeric>
#include <thread>

#include "HierarchyHelpers.h"
#include "lobe/btf/Btf.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/fit/Upsampling.h"
#include "lobe/util/Log.h"

namespace lobe {

using Clock = std::chrono::steady_clock;

using hierarchy::bandRows;
using hierarchy::sum;

HierarchicalFitter::HierarchicalFitter(const Pyramid& pyramid, FitSettings fit,
                                       HierarchySettings hierarchy, GradientBackend& backend,
                                       double inputMax)
    : pyramid_(pyramid), fit_(fit), h_(hierarchy), backend_(backend), inputMax_(inputMax) {
  fit_.validate();
  h_.validate();
}

int HierarchicalFitter::levelCount() const {
  return h_.enabled ? pyramid_.levelCount() : 1;
}

const TexelStore& HierarchicalFitter::store(int level) const {
  return h_.enabled ? pyramid_.level(level) : pyramid_.finest();
}

double HierarchicalFitter::now() const {
  return startSeconds_ + std::chrono::duration<double>(Clock::now() - clockStart_).count();
}

double HierarchicalFitter::levelNorm2(int level) {
  if (norm2_.empty()) norm2_.assign(std::size_t(levelCount()), -1.0);
  double& n2 = norm2_[std::size_t(level)];
  if (n2 >= 0.0) return n2;
  const TexelStore& st = store(level);
  std::vector<double> perRow(std::size_t(st.height()), 0.0);
  tbb::parallel_for(0, st.height(), [&](int y) {
    double acc = 0.0;
    for (int x = 0; x < st.width(); ++x) {
      const Imath::half* r = st.abrdf(y * st.width() + x);
      for (int k = 0; k < st.pairCount(); ++k)
        for (int c = 0; c < 3; ++c) {
          const double v = float(r[3 * k + c]);
          acc += double(st.sampling().weight(k)) * v * v;
        }
    }
    perRow[std::size_t(y)] = acc;
  });
  n2 = sum(perRow);
  return n2;
}

bool HierarchicalFitter::stopRequested(const Control& c) {
  while (c.paused && c.paused() && !(c.cancelled && c.cancelled()))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return c.cancelled && c.cancelled();
}

HierarchyState HierarchicalFitter::run(const Control& userControl, HierarchyState s) {
  startSeconds_ = s.seconds;
  clockStart_ = Clock::now();
  lastCheckpoint_ = now();
  // Events come from the fit as it goes; a heartbeat repeats the last one
  // (with the current time) when the fit is inside one long step (a band's
  // load, a large batch), so observers see at least two samples a second.
  Control control = userControl;
  std::mutex eventMutex;
  std::condition_variable stopHeartbeat;
  bool finished = false;
  HierarchyEvent last;
  bool haveLast = false;
  double lastEmit = 0.0;
  std::thread heartbeat;
  if (userControl.progress) {
    control.progress = [&](const HierarchyEvent& e) {
      std::lock_guard lock(eventMutex);
      last = e;
      haveLast = true;
      lastEmit = e.seconds;
      userControl.progress(e);
    };
    heartbeat = std::thread([&] {
      std::unique_lock lock(eventMutex);
      while (
          !stopHeartbeat.wait_for(lock, std::chrono::milliseconds(200), [&] { return finished; }))
        if (haveLast && now() - lastEmit >= 0.3) {
          HierarchyEvent e = last;
          e.seconds = now();
          e.levelEnd = false;  // a repeat, not the level's end again
          lastEmit = e.seconds;
          userControl.progress(e);
        }
    });
  }
  struct Join {
    std::thread& t;
    std::mutex& m;
    std::condition_variable& cv;
    bool& done;
    ~Join() {
      if (!t.joinable()) return;
      {
        std::lock_guard lock(m);
        done = true;
      }
      cv.notify_all();
      t.join();
    }
  } join{heartbeat, eventMutex, stopHeartbeat, finished};
  auto checkpoint = [&] {
    s.seconds = now();
    lastCheckpoint_ = s.seconds;
    if (control.checkpoint) control.checkpoint(s);
  };
  if (!h_.enabled) {
    if (!s.done) fitBruteForce(s, control);
    s.seconds = now();
    return s;
  }
  while (!s.done && !stopRequested(control)) {
    if (s.level == 0 && s.seed.empty()) {
      if (!fitCoarsest(s, control)) break;
    } else {
      if (!s.upsampled) {
        if (!s.seed.empty()) {
          // Incremental J: this level's earlier fit, grown, is the start.
          std::vector<double> grown = grownSeed(s), e;
          levelErrorSums(store(s.level), fit_, grown, backend_, inputMax_, h_.bandTexels, &e);
          startLevel(s, std::move(grown), std::move(e));
        } else if (!upsample(s, control)) {
          break;
        }
        checkpoint();
      }
      const int maxPasses =
          s.level + 1 == levelCount() && h_.finestPasses > 0 ? h_.finestPasses : h_.maxPasses;
      if (s.pass < maxPasses) {
        if (!pass(s, control)) break;
        const double E = sum(s.errors.back());
        const bool converged = s.passStartE - E <= h_.passTolerance * s.passStartE;
        s.passStartE = E;
        if (!converged && s.pass < maxPasses) {
          checkpoint();
          continue;
        }
      }
    }
    // The level is finished.
    const TexelStore& st = store(s.level);
    const double n2 = levelNorm2(s.level);
    LevelStats ls;
    ls.level = s.level;
    ls.width = st.width();
    ls.height = st.height();
    ls.passes = s.pass;
    ls.seRatioPercent = n2 > 0 ? 100.0 * sum(s.errors.back()) / n2 : 0.0;
    const double levelStart =
        s.stats.empty()
            ? 0.0
            : std::accumulate(s.stats.begin(), s.stats.end(), 0.0,
                              [](double a, const LevelStats& l) { return a + l.seconds; });
    ls.seconds = now() - levelStart;
    s.stats.push_back(ls);
    if (control.progress)
      control.progress(hierarchy::levelEndEvent(
          "level " + std::to_string(s.level + 1) + "/" + std::to_string(levelCount()) + ": done",
          s.level, levelCount(), s.pass, st.texelCount(), now(), sum(s.errors.back()),
          ls.seRatioPercent));
    if (s.level + 1 >= levelCount()) {
      s.done = true;
    } else {
      ++s.level;
      s.pass = 0;
      s.band = 0;
      s.upsampled = false;
    }
    checkpoint();
  }
  s.seconds = now();
  return s;
}

namespace {

// Above this J the coarsest level also fits ceil(J / 2) lobes (by the same rule),
// grows them to J with greedy lobes (appendGreedyLobe) and refines them with
// the full effort; each texel keeps the better of that and the direct J fit.
// More lobes then never start the hierarchy worse than fewer: the direct J = 24
// fit of the 1x1 level of @default ended at 0.86 % against 0.38 % at J = 16
// (docs/BENCHMARKS.md, "More lobes"), while every texel fitted on its own fell
// with J. The coarsest level has a texel or a few, so this costs little.
constexpr int kNestedLobes = 8;

// The coarsest fit of `settings.lobes` lobes into params, with its errors.
FitOutcome nestedCoarsestFit(GradientBackend& backend, const Btf& btf, const FitSettings& settings,
                             double bMax, const std::vector<int>& texels,
                             const FitObserver& observer, std::vector<double>& params,
                             std::vector<double>& errors) {
  TexelFitter fitter(backend, btf, settings);
  fitter.setBMax(bMax);
  FitOutcome out = fitter.fit(texels, params, observer);
  if (out.cancelled) return out;
  errors = fitter.errors(texels, params);
  if (settings.lobes <= kNestedLobes) return out;
  // The competitor runs quietly: its fewer lobes' errors are no point of this
  // level's curve.
  FitObserver quiet;
  quiet.cancelled = observer.cancelled;
  FitSettings fewer = settings;
  fewer.lobes = (settings.lobes + 1) / 2;
  std::vector<double> half, halfErrors;
  const FitOutcome h =
      nestedCoarsestFit(backend, btf, fewer, bMax, texels, quiet, half, halfErrors);
  out.evaluations += h.evaluations;
  out.abnormal += h.abnormal;
  if (h.cancelled) {
    out.cancelled = true;
    return out;
  }
  const ParameterLayout L = settings.layout();
  const std::size_t n = std::size_t(L.size()), nHalf = std::size_t(fewer.layout().size());
  std::vector<double> grown(params.size());
  tbb::parallel_for(std::size_t(0), texels.size(), [&](std::size_t i) {
    const std::size_t t = std::size_t(texels[i]);
    std::vector<double> x(half.begin() + std::ptrdiff_t(t * nHalf),
                          half.begin() + std::ptrdiff_t((t + 1) * nHalf));
    for (int j = fewer.lobes; j < L.J; ++j) {
      std::vector<double> next(std::size_t(ParameterLayout{j + 1, L.Np}.size()));
      appendGreedyLobe(btf, int(t), {j, L.Np}, x.data(), settings, bMax, next.data());
      x.swap(next);
    }
    std::copy(x.begin(), x.end(), grown.begin() + std::ptrdiff_t(t * n));
  });
  // The competitor's fitters bound the same data to the backend, so this
  // fitter's solves still see its own texels.
  const FitOutcome g = fitter.refine(
      texels, grown, {settings.maxRounds, settings.jointIterations, settings.lmIterations}, quiet);
  out.evaluations += g.evaluations;
  out.abnormal += g.abnormal;
  if (g.cancelled) {
    out.cancelled = true;
    return out;
  }
  const std::vector<double> grownErrors = fitter.errors(texels, grown);
  for (std::size_t i = 0; i < texels.size(); ++i) {
    const std::size_t t = std::size_t(texels[i]);
    if (!(grownErrors[i] < errors[i])) continue;
    errors[i] = grownErrors[i];
    std::copy(grown.begin() + std::ptrdiff_t(t * n), grown.begin() + std::ptrdiff_t((t + 1) * n),
              params.begin() + std::ptrdiff_t(t * n));
  }
  return out;
}

}  // namespace

// Level 0: the section 6.1 initial guess and Optimize, with restarts if Np > 3
// (and for J > kNestedLobes the nested competitor above).
bool HierarchicalFitter::fitCoarsest(HierarchyState& s, const Control& c) {
  const TexelStore& st = store(0);
  const Btf btf = st.load();
  TexelFitter fitter(backend_, btf, fit_);
  fitter.setBMax(inputMax_);
  std::vector<int> texels(std::size_t(btf.texelCount()));
  std::iota(texels.begin(), texels.end(), 0);
  std::vector<double> params;
  FitObserver o;
  const double total = sum(fitter.norm2());
  o.progress = [&](const FitStatus& f) {
    if (!c.progress) return;
    HierarchyEvent e;
    e.stage = "level 1/" + std::to_string(levelCount()) + ": " + f.stage;
    e.level = 0;
    e.levelCount = levelCount();
    e.texelsDone = f.texelsDone;
    e.texelsTotal = f.texelsTotal;
    e.seconds = now();
    e.seRatioPercent = f.seRatioPercent;
    e.E = f.seRatioPercent / 100.0 * total;
    c.progress(e);
  };
  o.cancelled = [&] { return c.cancelled && c.cancelled(); };
  std::vector<double> errors;
  const FitOutcome out =
      nestedCoarsestFit(backend_, btf, fit_, inputMax_, texels, o, params, errors);
  if (out.cancelled) return false;
  s.abnormal += out.abnormal;
  s.params = {params};
  s.errors = {errors};
  s.pass = 1;
  s.upsampled = true;
  s.passStartE = sum(s.errors[0]);
  return true;
}

// Eq. (13)-(14) for every texel of s.level, band by band.
bool HierarchicalFitter::upsample(HierarchyState& s, const Control& c) {
  const int i = s.level;
  const TexelStore& child = store(i);
  const TexelStore& parent = store(i - 1);
  const ParameterLayout L = fit_.layout();
  const int n = L.size();
  const int W = child.width(), H = child.height(), pw = parent.width(), ph = parent.height();
  const int r = h_.upsamplingRadius;
  std::vector<double> lower(n), upper(n);
  std::vector<double> params(std::size_t(child.texelCount()) * n);
  std::vector<double> errors(std::size_t(child.texelCount()));
  const std::vector<double>& parentParams = s.params[std::size_t(i - 1)];
  const int rows = bandRows(child, h_.bandTexels);
  double doneE = 0.0, doneNorm2 = 0.0;  // over the bands upsampled so far
  const auto report = [&](int texelsDone, double seRatioPercent) {
    if (!c.progress) return;
    HierarchyEvent ev;
    ev.stage = "level " + std::to_string(i + 1) + "/" + std::to_string(levelCount()) + ": upsample";
    ev.level = i;
    ev.levelCount = levelCount();
    ev.texelsDone = texelsDone;
    ev.texelsTotal = W * H;
    ev.seconds = now();
    ev.E = doneE;
    ev.seRatioPercent = seRatioPercent;
    c.progress(ev);
  };
  for (int y0 = 0; y0 < H && !stopRequested(c); y0 += rows) {
    const int y1 = std::min(H, y0 + rows);
    const Btf band = child.load(0, y0, W, y1 - y0);
    const int py0 = std::max(0, y0 / 2 - r), py1 = std::min(ph, (y1 - 1) / 2 + r + 1);
    const Btf parents = parent.load(0, py0, pw, py1 - py0);
    TexelFitter fitter(backend_, band, fit_);
    fitter.setBMax(inputMax_);
    if (y0 == 0) fitter.bounds(L, 0, n, lower.data(), upper.data());
    auto upsampleTexel = [&](int t) {
      const int x = t % W, y = y0 + t / W;
      const std::vector<int> window = parentWindow(x, y, pw, ph, r);
      std::vector<const float*> data;
      std::vector<const double*> p;
      int centre = 0;
      for (std::size_t q = 0; q < window.size(); ++q) {
        const int px = window[q] % pw, py = window[q] / pw;
        if (px == x / 2 && py == y / 2) centre = int(q);
        data.push_back(parents.abrdf((py - py0) * pw + px));
        p.push_back(parentParams.data() + std::size_t(window[q]) * n);
      }
      const std::vector<double> w = upsamplingWeights(band.abrdf(t), data, band.pairCount(),
                                                      band.sampling().weights(), centre);
      blendParameters(L, p, w, lower.data(), upper.data(),
                      params.data() + (std::size_t(y0) * W + std::size_t(t)) * n);
    };
    // In slices, so that progress (and the trace) keeps coming. The SE ratio is
    // that of the bands evaluated so far; before the first, this level has no
    // error yet and counts as the zero model (100 %), as a texel fit's start does
    // (the coarser level's figure here put its lower error on this level's curve).
    constexpr int kSlice = 2048;
    for (int t0 = 0; t0 < band.texelCount(); t0 += kSlice) {
      tbb::parallel_for(t0, std::min(band.texelCount(), t0 + kSlice), upsampleTexel);
      report(y0 * W + std::min(band.texelCount(), t0 + kSlice),
             doneNorm2 > 0 ? 100.0 * doneE / doneNorm2 : 100.0);
    }
    // The unconstrained weights of Eq. (13) can be large and of both signs
    // where parents are nearly collinear, and a blend of nonlinear parameters
    // with such weights can be far worse than any parent (a negative blended
    // bandwidth turns a lobe into a spike). So the blend is kept where its
    // E_err is no worse than the central parent's, else the parent is copied.
    // The errors also let the trace continue from where the parents left off.
    std::vector<int> texels(std::size_t(band.texelCount()));
    std::iota(texels.begin(), texels.end(), 0);
    std::vector<double> local(params.begin() + std::ptrdiff_t(y0) * W * n,
                              params.begin() + std::ptrdiff_t(y1) * W * n);
    std::vector<double> copied(local.size());
    for (int t = 0; t < band.texelCount(); ++t) {
      const int x = t % W, y = y0 + t / W;
      const std::size_t centre =
          std::size_t(std::min(y / 2, ph - 1)) * pw + std::size_t(std::min(x / 2, pw - 1));
      std::copy(parentParams.begin() + std::ptrdiff_t(centre * n),
                parentParams.begin() + std::ptrdiff_t((centre + 1) * n),
                copied.begin() + std::ptrdiff_t(std::size_t(t) * n));
    }
    std::vector<double> e = fitter.errors(texels, local);
    const std::vector<double> eCopy = fitter.errors(texels, copied);
    for (int t = 0; t < band.texelCount(); ++t)
      if (!(e[std::size_t(t)] <= eCopy[std::size_t(t)])) {
        e[std::size_t(t)] = eCopy[std::size_t(t)];
        std::copy(copied.begin() + std::ptrdiff_t(std::size_t(t) * n),
                  copied.begin() + std::ptrdiff_t(std::size_t(t + 1) * n),
                  params.begin() + std::ptrdiff_t((std::size_t(y0) * W + std::size_t(t)) * n));
      }
    std::copy(e.begin(), e.end(), errors.begin() + std::ptrdiff_t(y0) * W);
    doneE += std::accumulate(e.begin(), e.end(), 0.0);
    doneNorm2 += std::accumulate(fitter.norm2().begin(), fitter.norm2().end(), 0.0);
    report(y1 * W, doneNorm2 > 0 ? 100.0 * doneE / doneNorm2 : 0.0);
  }
  if (stopRequested(c)) return false;
  startLevel(s, std::move(params), std::move(errors));
  return true;
}

void HierarchicalFitter::startLevel(HierarchyState& s, std::vector<double> params,
                                    std::vector<double> errors) {
  s.valid.assign(errors.size(), 0);
  s.passStartE = sum(errors);
  s.params.push_back(std::move(params));
  s.errors.push_back(std::move(errors));
  s.upsampled = true;
  s.pass = 0;
  s.band = 0;
}

std::vector<double> HierarchicalFitter::grownSeed(const HierarchyState& s) {
  const TexelStore& st = store(s.level);
  const ParameterLayout to = fit_.layout();
  const int W = st.width(), H = st.height();
  const std::vector<double>& old = s.seed[std::size_t(s.level)];
  std::vector<double> out(std::size_t(st.texelCount()) * std::size_t(to.size()));
  const int rows = bandRows(st, h_.bandTexels);
  for (int y0 = 0; y0 < H; y0 += rows) {
    const int y1 = std::min(H, y0 + rows);
    const Btf band = st.load(0, y0, W, y1 - y0);
    TexelFitter fitter(backend_, band, fit_);
    fitter.setBMax(inputMax_);
    tbb::parallel_for(0, band.texelCount(), [&](int t) {
      const std::size_t g = std::size_t(y0) * W + std::size_t(t);
      std::vector<double> x(
          old.begin() + std::ptrdiff_t(g * std::size_t(ParameterLayout{s.seedLobes, to.Np}.size())),
          old.begin() +
              std::ptrdiff_t((g + 1) * std::size_t(ParameterLayout{s.seedLobes, to.Np}.size())));
      for (int j = s.seedLobes; j < to.J; ++j) {
        const ParameterLayout from{j, to.Np};
        std::vector<double> next(std::size_t(ParameterLayout{j + 1, to.Np}.size()));
        appendGreedyLobe(band, t, from, x.data(), fit_, fitter.bMax(), next.data());
        x.swap(next);
      }
      std::copy(x.begin(), x.end(), out.begin() + std::ptrdiff_t(g * std::size_t(to.size())));
    });
  }
  return out;
}

// One pass of Optimize with smoothness over the level, from band s.band on.
void HierarchicalFitter::fitBruteForce(HierarchyState& s, const Control& c) {
  const TexelStore& st = store(0);
  const int n = fit_.layout().size();
  const int W = st.width(), H = st.height();
  if (s.params.empty()) {
    s.params.assign(1, std::vector<double>(std::size_t(st.texelCount()) * n, 0.0));
    s.errors.assign(1, std::vector<double>(std::size_t(st.texelCount()), 0.0));
    s.level = 0;
    s.band = 0;
  }
  const int rows = bandRows(st, h_.bandTexels);
  const int bands = (H + rows - 1) / rows;
  double doneE = 0.0, doneN2 = 0.0;  // bands finished in this run
  for (int b = s.band; b < bands; ++b) {
    if (stopRequested(c)) return;
    const int y0 = b * rows, y1 = std::min(H, y0 + rows);
    const Btf band = st.load(0, y0, W, y1 - y0);
    TexelFitter fitter(backend_, band, fit_);
    fitter.setBMax(inputMax_);
    std::vector<int> texels(std::size_t(band.texelCount()));
    std::iota(texels.begin(), texels.end(), 0);
    std::vector<double> local;
    const double bandNorm2 = sum(fitter.norm2());
    FitObserver o;
    o.progress = [&](const FitStatus& f) {
      if (!c.progress) return;
      HierarchyEvent e;
      e.stage = "no hierarchy: " + f.stage;
      e.levelCount = 1;
      e.pass = 1;
      e.texelsDone = y0 * W + f.texelsDone;
      e.texelsTotal = W * H;
      e.seconds = now();
      // Over the texels fitted so far: finished bands and this one as it stands.
      e.E = doneE + f.seRatioPercent / 100.0 * bandNorm2;
      e.seRatioPercent = doneN2 + bandNorm2 > 0 ? 100.0 * e.E / (doneN2 + bandNorm2) : 0.0;
      c.progress(e);
    };
    o.cancelled = [&] { return c.cancelled && c.cancelled(); };
    if (fitter.fit(texels, local, o).cancelled) return;
    const std::vector<double> e = fitter.errors(texels, local);
    std::copy(local.begin(), local.end(),
              s.params[0].begin() + std::ptrdiff_t(std::size_t(y0) * W * n));
    std::copy(e.begin(), e.end(), s.errors[0].begin() + std::ptrdiff_t(std::size_t(y0) * W));
    doneE += sum(e);
    doneN2 += bandNorm2;
    s.band = b + 1;
    if (c.checkpoint && now() - lastCheckpoint_ >= c.checkpointSeconds) {
      s.seconds = now();
      lastCheckpoint_ = s.seconds;
      c.checkpoint(s);
    }
  }
  s.pass = 1;
  s.band = 0;
  LevelStats ls;
  ls.width = W;
  ls.height = H;
  ls.passes = 1;
  ls.seconds = now();
  const double n2 = levelNorm2(0);
  ls.seRatioPercent = n2 > 0 ? 100.0 * sum(s.errors[0]) / n2 : 0.0;
  s.stats = {ls};
  s.done = true;
  if (c.progress)
    c.progress(hierarchy::levelEndEvent("done", 0, 1, 1, W * H, now(), sum(s.errors[0]),
                                        ls.seRatioPercent));
}

}  // namespace lobe

namespace lobe {

metrics::ErrorSums levelErrorSums(const TexelStore& store, const FitSettings& settings,
                                  const std::vector<double>& params, GradientBackend& backend,
                                  double inputMax, std::size_t bandTexels,
                                  std::vector<double>* perTexel) {
  const ParameterLayout L = settings.layout();
  const int W = store.width(), H = store.height();
  const int rows = bandRows(store, bandTexels);
  metrics::ErrorSums sums;
  sums.peak = inputMax;
  sums.count = std::int64_t(store.texelCount()) * store.pairCount() * 3;
  if (perTexel) perTexel->assign(std::size_t(store.texelCount()), 0.0);
  for (int y0 = 0; y0 < H; y0 += rows) {
    const int y1 = std::min(H, y0 + rows);
    const Btf band = store.load(0, y0, W, y1 - y0);
    TexelFitter fitter(backend, band, settings);
    std::vector<int> texels(std::size_t(band.texelCount()));
    std::iota(texels.begin(), texels.end(), 0);
    const std::vector<double> local(
        params.begin() + std::ptrdiff_t(std::size_t(y0) * W * L.size()),
        params.begin() + std::ptrdiff_t(std::size_t(y1) * W * L.size()));
    const std::vector<double> e = fitter.errors(texels, local);
    for (std::size_t t = 0; t < e.size(); ++t) {
      sums.squaredError += e[t];
      sums.squaredReference += fitter.norm2()[t];
      if (perTexel) (*perTexel)[std::size_t(y0) * W + t] = e[t];
    }
  }
  return sums;
}

}  // namespace lobe

#include "lobe/ui/fit/FitController.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <numeric>
#include <optional>

#include "edit/EditCommands.h"
#include "fit/FitCommand.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/gpu/BackendChoice.h"
#include "lobe/job/FitJob.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/util/Error.h"

namespace lobe::ui {

// What the worker and the GUI thread share for one run. Progress and error
// maps are coalesced: the worker keeps only the newest and posts one delivery
// at a time, so a fast fit never floods the event loop, only the
// newest is rendered.
struct FitController::Shared {
  std::atomic<bool> cancel{false}, pause{false};
  std::mutex mutex;
  std::condition_variable wake;              // pause -> resume or cancel
  std::optional<HierarchySettings> changed;  // resumeWith's settings, under mutex
  FitProgress latest;                        // under mutex
  std::atomic<bool> progressPosted{false};
  int errorLevel = 0, errorWidth = 0, errorHeight = 0;  // under mutex
  QVector<float> errors;                                // under mutex
  std::atomic<bool> errorsPosted{false};
};

namespace {

// The fit yields the CPU to the GUI thread: a niceness of +5 for the worker,
// inherited by the threads it starts (the TBB workers, the fitter's
// heartbeat). Best effort; an unprivileged process may always lower itself.
void lowerPriority() {
  const auto tid = id_t(syscall(SYS_gettid));
  errno = 0;
  const int current = getpriority(PRIO_PROCESS, tid);
  if (errno == 0) setpriority(PRIO_PROCESS, tid, std::min(19, current + 5));
}

// The panel's gl falls back to cpu with a notice, as `lobe fit --backend auto` does.
std::unique_ptr<GradientBackend> makeBackend(const QString& name,
                                             const std::function<void(QString)>& notice,
                                             std::string& renderer) {
  if (name != "cpu" && name != "gl")
    throw InputError("fit: backend must be cpu or gl, got '" + name.toStdString() + "'");
  gpu::BackendChoice choice = gpu::chooseBackend(name == "gl" ? "auto" : "cpu", "fit");
  if (!choice.fallback.empty())
    notice(QString("fit: backend gl: %1; using the cpu backend")
               .arg(QString::fromStdString(choice.fallback)));
  renderer = choice.glRenderer;
  return std::move(choice.backend);
}

QString runLabel(const FitSettings& s) {
  return QString("J=%1 Np=%2 %3")
      .arg(s.lobes)
      .arg(s.variates)
      .arg(QString::fromStdString(toString(s.parameterization)));
}

}  // namespace

FitController::FitController(StudioDocument* document, QObject* parent)
    : QObject(parent), doc_(document) {
  qRegisterMetaType<lobe::ui::FitProgress>();
}

FitController::~FitController() {
  if (shared_) {
    {
      // Under the mutex, or a worker about to wait in pause could miss it.
      std::lock_guard lock(shared_->mutex);
      shared_->cancel = true;
    }
    shared_->wake.notify_all();
  }
  if (worker_.joinable()) worker_.join();
  if (finished_.joinable()) finished_.join();
  if (running_ && doc_) doc_->setBusy(false);
}

void FitController::launch(bool refining) {
  if (finished_.joinable()) finished_.join();
  shared_ = std::make_shared<Shared>();
  running_ = true;
  paused_ = false;
  refining_ = refining;
  doc_->setBusy(true);
  emit runningChanged(true);
}

void FitController::done() {
  // The worker posts its result as its last act, but then still unwinds (the
  // fitter, the level pyramid, the texel store): joining it here would hold the
  // GUI thread for as long as that takes. It is joined when the next run starts,
  // or in the destructor.
  if (finished_.joinable()) finished_.join();
  finished_ = std::move(worker_);
  shared_.reset();
  const bool wasPaused = paused_;
  running_ = paused_ = refining_ = false;
  doc_->setBusy(false);
  if (wasPaused) emit pausedChanged(false);
  emit runningChanged(false);
}

void FitController::start(const FitRequest& request) {
  try {
    if (running_) throw InputError("fit: a fit is already running");
    if (doc_->busy()) throw InputError("fit: the document is busy");
    if (!doc_->hasInput()) throw InputError("fit: no input is open");
    request.settings.validate();
    request.hierarchy.validate();
    if (request.backend != "cpu" && request.backend != "gl")
      throw InputError("fit: backend must be cpu or gl, got '" + request.backend.toStdString() +
                       "'");
  } catch (const std::exception& e) {
    emit failed(QString::fromUtf8(e.what()));
    return;
  }
  request_ = request;
  ++run_;
  launch(false);
  emit started(run_, runLabel(request.settings));
  worker_ = std::thread(&FitController::runFit, this, shared_, request, run_);
}

void FitController::pause() {
  if (!running_ || refining_ || paused_ || shared_->pause) return;
  shared_->pause = true;  // pausedChanged(true) once the worker has stopped
}

void FitController::resume() {
  if (!running_ || !shared_->pause) return;
  {
    std::lock_guard lock(shared_->mutex);
    shared_->pause = false;
  }
  shared_->wake.notify_all();
}

void FitController::resumeWith(const HierarchySettings& changed) {
  if (!running_ || !shared_->pause) return;
  try {
    changed.validate();
  } catch (const std::exception& e) {
    emit failed(QString::fromUtf8(e.what()));
    return;
  }
  {
    std::lock_guard lock(shared_->mutex);
    shared_->changed = changed;
  }
  resume();
}

void FitController::cancel() {
  if (!running_) return;
  {
    std::lock_guard lock(shared_->mutex);
    shared_->cancel = true;
  }
  shared_->wake.notify_all();
}

// Everything the GUI sees arrives through queued calls on this object; a
// delivery whose run is over (shared_ replaced) is dropped.
void FitController::postToGui(const std::shared_ptr<Shared>& sh, std::function<void()> f) {
  QMetaObject::invokeMethod(
      this,
      [this, sh, f = std::move(f)] {
        if (shared_ == sh) f();
      },
      Qt::QueuedConnection);
}

// At most one progress delivery is queued at a time; it carries the latest
// sample when it runs, so a fast worker never floods the event loop.
void FitController::postLatestProgress(const std::shared_ptr<Shared>& sh) {
  if (sh->progressPosted.exchange(true)) return;
  postToGui(sh, [this, sh] {
    FitProgress p;
    {
      std::lock_guard lock(sh->mutex);
      sh->progressPosted = false;
      p = sh->latest;
    }
    emit progress(p);
  });
}

void FitController::runFit(std::shared_ptr<Shared> sh, FitRequest req, int run) {
  lowerPriority();
  auto post = [this, sh](std::function<void()> f) { postToGui(sh, std::move(f)); };
  auto fail = [&](const QString& what) {
    post([this, what] {
      done();
      emit failed(what);
    });
  };
  try {
    std::optional<tbb::global_control> threads;
    // Process-wide while the fit runs (TBB's limit has no narrower scope).
    if (req.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, req.threads);
    const int usedThreads =
        int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    const Pyramid& pyramid = doc_->pyramid();  // immutable while the document is busy
    FitJobSpec spec;
    spec.input = doc_->inputSpec().toStdString();
    spec.settings = req.settings;
    spec.hierarchy = req.hierarchy;
    spec.threads = usedThreads;
    spec.checkpointSeconds = 0.5;  // the error map's refresh at band ends
    BackendFactory factory = [&] {
      FitBackend b;
      b.backend = makeBackend(
          req.backend, [&](QString m) { post([this, m] { emit message(m); }); }, b.glRenderer);
      return b;
    };
    FitJob job(pyramid, doc_->inputMax(), factory, spec);

    FitJobEvents events;
    events.state = [&](const HierarchicalFitter& fitter, const HierarchyState& st) {
      if (st.errors.empty()) return;
      const int level = int(st.errors.size()) - 1;
      const TexelStore& ls = fitter.store(level);
      {
        std::lock_guard lock(sh->mutex);
        sh->errorLevel = level;
        sh->errorWidth = ls.width();
        sh->errorHeight = ls.height();
        sh->errors.resize(qsizetype(st.errors.back().size()));
        std::copy(st.errors.back().begin(), st.errors.back().end(), sh->errors.begin());
      }
      if (sh->errorsPosted.exchange(true)) return;
      post([this, sh] {
        int lv, w, ht;
        QVector<float> e;
        {
          std::lock_guard lock(sh->mutex);
          sh->errorsPosted = false;
          lv = sh->errorLevel;
          w = sh->errorWidth;
          ht = sh->errorHeight;
          e = sh->errors;
        }
        emit levelErrors(lv, w, ht, e);
      });
    };
    events.progress = [&](const HierarchyEvent& e) {
      {
        std::lock_guard lock(sh->mutex);
        sh->latest = {run,           QString::fromStdString(e.stage),
                      e.level,       e.levelCount,
                      e.pass,        e.texelsDone,
                      e.texelsTotal, e.seconds,
                      e.E,           e.seRatioPercent};
      }
      postLatestProgress(sh);
    };
    // Pause is a stop that keeps the state (see the header).
    events.stopRequested = [&] { return sh->cancel || sh->pause; };
    for (;;) {
      FitJobResult result = job.run(events);
      if (result.project) {
        auto project = std::make_shared<Project>(std::move(*result.project));
        // The backend goes first (a GL context takes a while to tear down), so
        // that it is gone before the GUI can start the next run, whose
        // launch() joins this thread.
        job.releaseBackend();
        post([this, project] {
          const double se = project->report.value("se_ratio_percent", 0.0);
          const double seconds = project->report.value("fit_seconds", 0.0);
          doc_->undoStack()->push(new FitCommand(doc_, std::move(*project)));
          done();
          emit finished(se, seconds);
        });
        return;
      }
      if (!sh->cancel) {
        post([this] {
          paused_ = true;
          emit pausedChanged(true);
        });
        std::unique_lock lock(sh->mutex);
        sh->wake.wait(lock, [&] { return sh->cancel || !sh->pause; });
        if (sh->changed) {
          job.changeHierarchy(*sh->changed);
          sh->changed.reset();
        }
      }
      if (sh->cancel) {
        job.releaseBackend();
        post([this] {
          done();
          emit cancelled();
        });
        return;
      }
      post([this] {
        paused_ = false;
        emit pausedChanged(false);
      });
    }
  } catch (const std::exception& e) {
    fail(QString::fromUtf8(e.what()));
  }
}

void FitController::refine(const QVector<int>& texels, const QString& backend) {
  try {
    if (running_ || doc_->busy()) throw InputError("refit: a fit is running");
    if (!doc_->hasProject()) throw InputError("refit: there is no fitted project");
    if (texels.isEmpty()) throw InputError("refit: no texel is picked or selected");
  } catch (const std::exception& e) {
    emit failed(QString::fromUtf8(e.what()));
    return;
  }
  launch(true);
  worker_ = std::thread(&FitController::runRefine, this, shared_, texels, backend, run_);
}

void FitController::runRefine(std::shared_ptr<Shared> sh, QVector<int> texels, QString backendName,
                              int run) {
  lowerPriority();
  auto post = [this, sh](std::function<void()> f) { postToGui(sh, std::move(f)); };
  try {
    // The document is busy and edits are refused meanwhile, so its project
    // and store do not change under this thread.
    const TexelStore& store = doc_->store();
    const Project& project = doc_->project();
    const ParameterLayout L = project.settings.layout();
    const std::size_t n = std::size_t(L.size());
    const int W = store.width();
    int x0 = W, y0 = store.height(), x1 = -1, y1 = -1;
    for (int t : texels) {
      x0 = std::min(x0, t % W);
      x1 = std::max(x1, t % W);
      y0 = std::min(y0, t / W);
      y1 = std::max(y1, t / W);
    }
    const int w = x1 - x0 + 1, hgt = y1 - y0 + 1;
    std::string renderer;
    std::unique_ptr<GradientBackend> backend = makeBackend(
        backendName, [&](QString m) { post([this, m] { emit message(m); }); }, renderer);
    const Btf btf = store.load(x0, y0, w, hgt);
    TexelFitter fitter(*backend, btf, project.settings);
    fitter.setBMax(doc_->inputMax());
    std::vector<int> local;
    std::vector<double> params(std::size_t(w) * std::size_t(hgt) * n, 0.0);
    std::vector<double> before;
    for (int t : texels) {
      const int l = (t / W - y0) * w + (t % W - x0);
      local.push_back(l);
      std::copy_n(project.params.begin() + std::ptrdiff_t(std::size_t(t) * n), n,
                  params.begin() + std::ptrdiff_t(std::size_t(l) * n));
      before.insert(before.end(), project.params.begin() + std::ptrdiff_t(std::size_t(t) * n),
                    project.params.begin() + std::ptrdiff_t(std::size_t(t + 1) * n));
    }
    const std::vector<double> start = params;
    const std::vector<double> e0 = fitter.errors(local, params);  // Eq. (10)
    FitObserver o;
    o.progress = [&](const FitStatus& f) {
      {
        std::lock_guard lock(sh->mutex);
        sh->latest = {run,
                      "refit: " + QString::fromStdString(f.stage),
                      0,
                      1,
                      1,
                      f.texelsDone,
                      f.texelsTotal,
                      f.seconds,
                      0.0,
                      f.seRatioPercent};
      }
      postLatestProgress(sh);
    };
    o.cancelled = [&] { return bool(sh->cancel); };
    if (fitter.refine(local, params, o).cancelled) {
      backend.reset();
      post([this] {
        done();
        emit cancelled();
      });
      return;
    }
    std::vector<double> e1 = fitter.errors(local, params);
    std::vector<double> after;
    QVector<double> errBefore, errAfter;
    for (std::size_t i = 0; i < local.size(); ++i) {
      const std::size_t l = std::size_t(local[i]);
      // The refine minimises E_err from this start, so it should not rise;
      // where it did (a solver's abnormal stop), the start is kept.
      const std::vector<double>& src = e1[i] < e0[i] ? params : start;
      after.insert(after.end(), src.begin() + std::ptrdiff_t(l * n),
                   src.begin() + std::ptrdiff_t((l + 1) * n));
      errBefore.push_back(e0[i]);
      errAfter.push_back(std::min(e0[i], e1[i]));
    }
    backend.reset();
    post([this, texels, before = std::move(before), after = std::move(after), errBefore, errAfter] {
      doc_->setBusy(false);  // the command's redo writes the document
      doc_->undoStack()->push(
          new SetParamsCommand(doc_, texels, before, after, QObject::tr("Refit from here")));
      done();
      emit refined(texels, errBefore, errAfter);
    });
  } catch (const std::exception& e) {
    const QString what = QString::fromUtf8(e.what());
    post([this, what] {
      done();
      emit failed(what);
    });
  }
}

}  // namespace lobe::ui

#pragma once
// Runs fits for lobe-studio on a worker thread and reports back on the GUI
// thread. Wiring: FitPanel owns one (FitPanel::controller()); connect its
// signals to anything that shows live fit data (ErrorMapView::setController
// does), and its failed(QString) to the main window's error dialog. The
// LobeEditor's "Refit from here" uses the same object when given it
// (LobeEditor::setFitController), so the panel shows that progress too.
//
// A fit is HierarchicalFitter::run on the document's pyramid (which stays
// immutable: the document is busy() meanwhile). Pause stops the run at the
// next lockstep step and keeps its HierarchyState; resume runs again from that
// state (possibly with new smoothness weights and pass limits), so paused time
// is not fitting time, exactly as `lobe fit --resume` continues a checkpoint.
// The finished fit becomes the document's project through the undoable
// command "Fit" (undo restores the previous project), with the report of
// `lobe fit` (fit/FitResult.h).

#include <QObject>
#include <QString>
#include <QVector>
#include <functional>
#include <memory>
#include <thread>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/HierarchicalFitter.h"

namespace lobe::ui {

class StudioDocument;

struct FitRequest {
  FitSettings settings;
  HierarchySettings hierarchy;
  QString backend = "cpu";  // "cpu" or "gl" (an OpenGL 4.3 context made on the worker)
  int threads = 0;          // TBB threads; 0: all
};

// One sample of a running fit (HierarchyEvent, for the GUI).
struct FitProgress {
  int run = 0;  // FitController::runIndex() of the fit it belongs to
  QString stage;
  int level = 0, levelCount = 0, pass = 0;
  int texelsDone = 0, texelsTotal = 0;
  double seconds = 0.0;  // fitting time (pauses excluded)
  double E = 0.0;
  double seRatioPercent = 0.0;
};

class FitController : public QObject {
  Q_OBJECT

 public:
  explicit FitController(StudioDocument* document, QObject* parent = nullptr);
  ~FitController() override;  // cancels a running fit and waits for its thread

  StudioDocument* document() const { return doc_; }
  bool isRunning() const { return running_; }
  bool isPaused() const { return paused_; }
  bool isRefining() const { return running_ && refining_; }
  int runIndex() const { return run_; }  // 1 for the first fit, +1 per start
  const FitRequest& request() const { return request_; }

 public slots:
  // Starts a fit of the whole input; failed() if one runs, there is no input
  // or the settings are invalid.
  void start(const FitRequest& request);
  void pause();
  // Continues a paused fit; with `changed`, its smoothness weights and pass
  // limits replace the running ones (J, Np and the parameterization stay).
  void resume();
  void resumeWith(const HierarchySettings& changed);
  void cancel();
  // "Refit from here": TexelFitter::refine of `texels` (finest level) from
  // the project's current parameters, without the smoothness prior. A texel
  // whose E_err the refine did not lower keeps its parameters. The result is
  // the undoable command "Refit from here".
  void refine(const QVector<int>& texels, const QString& backend = "cpu");

 signals:
  void started(int run, const QString& label);  // label: "J=8 Np=3 optimized"
  void progress(const lobe::ui::FitProgress& progress);
  // E_err (Eq. 10) per texel of the level being fitted, row-major w x h.
  void levelErrors(int level, int width, int height, const QVector<float>& errors);
  void pausedChanged(bool paused);
  void message(const QString& text);  // e.g. the GL fallback
  // The project is in the document (command "Fit" pushed).
  void finished(double seRatioPercent, double seconds);
  // The refit is in the document; E_err per texel before and after.
  void refined(const QVector<int>& texels, const QVector<double>& errorBefore,
               const QVector<double>& errorAfter);
  void cancelled();
  void failed(const QString& message);
  void runningChanged(bool running);

 private:
  struct Shared;
  void launch(bool refining);
  void done();
  void postToGui(const std::shared_ptr<Shared>& shared, std::function<void()> f);
  void postLatestProgress(const std::shared_ptr<Shared>& shared);
  // The worker threads' bodies; `run` is the run index at their start.
  void runFit(std::shared_ptr<Shared> shared, FitRequest request, int run);
  void runRefine(std::shared_ptr<Shared> shared, QVector<int> texels, QString backend, int run);

  StudioDocument* doc_;
  FitRequest request_;
  std::shared_ptr<Shared> shared_;
  std::thread worker_;
  // A worker that has posted its result and may still be unwinding; joined when
  // the next run starts, or in the destructor (see done()).
  std::thread finished_;
  bool running_ = false, paused_ = false, refining_ = false;
  int run_ = 0;
};

}  // namespace lobe::ui

Q_DECLARE_METATYPE(lobe::ui::FitProgress)

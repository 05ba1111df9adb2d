#pragma once
// The state every panel of lobe-studio shows and edits: the input BTF (its
// pyramid), the fitted project, the picked texel and the selected region, the
// chosen (light, view) pair and the display settings. Panels observe its
// signals. Edits of parameters go through its QUndoStack (ui/edit), and a fit
// (ui/fit) hands its result back with setProject or setTexelParams.
//
// Everything here runs on the GUI thread. A fit worker reads the pyramid,
// which is immutable while a fit runs (openInput is refused then: see busy()).

#include <QObject>
#include <QRect>
#include <QSet>
#include <QString>
#include <QUndoStack>
#include <QVector>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "lobe/btf/TexelStore.h"
#include "lobe/model/ParameterLayout.h"
#include "lobe/project/Project.h"

namespace lobe::ui {

// Error: |rho - rho^| per texel in false colour with its scale (BtfView).
enum class DisplayMode { Raw, Fitted, Difference, Error };

class StudioDocument : public QObject {
  Q_OBJECT

 public:
  explicit StudioDocument(QObject* parent = nullptr);
  ~StudioDocument() override;

  // ---- The input BTF -------------------------------------------------------
  // INPUT as the CLI takes it (io::openInput + io::inputStore, then the
  // pyramid). Throws lobe::InputError("<spec>: <problem>"); on error the
  // document is unchanged. Clears the project unless keepProject.
  void openInput(const QString& spec, bool keepProject = false);
  // openInput in two halves, for opening without blocking the window: the
  // input read, its store and pyramid built (any thread; throws InputError;
  // `progress` as StoreBuildOptions::progress), then installed (GUI thread).
  struct PreparedInput {
    QString spec;
    std::shared_ptr<Pyramid> pyramid;
    double inputMax = 0.0;
  };
  static PreparedInput prepareInput(const QString& spec,
                                    std::function<bool(std::size_t, std::size_t)> progress = {});
  void installInput(PreparedInput prepared, bool keepProject = false);
  bool hasInput() const { return pyramid_ != nullptr; }
  const QString& inputSpec() const { return inputSpec_; }
  const Pyramid& pyramid() const { return *pyramid_; }  // hasInput() only
  const TexelStore& store() const { return pyramid_->finest(); }
  const Sampling& sampling() const { return store().sampling(); }
  int width() const { return hasInput() ? store().width() : 0; }
  int height() const { return hasInput() ? store().height() : 0; }
  // max |value| of the finest level (b_max, section 7.2), for the fitter.
  double inputMax() const { return inputMax_; }
  // rho_t(k): the raw ABRDF of one texel, K x 3 floats, pair-major.
  std::vector<float> rawAbrdf(int texel) const;

  // ---- The fitted project ---------------------------------------------------
  bool hasProject() const { return project_.has_value(); }
  const Project& project() const { return *project_; }  // hasProject() only
  ParameterLayout layout() const { return project_->settings.layout(); }
  // The finest level's parameters of one texel (layout().size() values).
  std::vector<double> texelParams(int texel) const;
  // rho^_t(k) of Eq. (8)/(11) for every pair of the sampling, K x 3 floats.
  std::vector<float> fittedAbrdf(int texel) const;
  // The texel's SE ratio in percent (Eq. (21) restricted to one texel), of the
  // whole model whatever lobes are soloed or hidden.
  double texelSeRatioPercent(int texel) const;

  // ---- Solo and hide of lobes (view state: no undo step, not saved) ---------
  // The views show the soloed lobes (every lobe when none is soloed) less the
  // hidden ones; lobe j is the same index at every texel. shownParams is a
  // texel's parameters with mu_j = 0 for every lobe not shown, so that
  // model::evaluate of it is the sum of the shown lobes' mu_j G_j (Eq. (8)).
  bool lobeSoloed(int j) const { return solo_.contains(j); }
  bool lobeHidden(int j) const { return hidden_.contains(j); }
  bool lobeShown(int j) const {
    return (solo_.isEmpty() || solo_.contains(j)) && !hidden_.contains(j);
  }
  bool showsEveryLobe() const;
  void setLobeSoloed(int j, bool on);
  void setLobeHidden(int j, bool on);
  void showEveryLobe();
  std::vector<double> shownParams(int texel) const;
  // Zeroes mu_j of the lobes not shown in packed parameter vectors (any count
  // of texels of layout().size() values each).
  void maskToShownLobes(std::vector<double>& packed) const;

  // A new project (a fit's result or an opened file). The undo history is
  // cleared unless keepHistory (a refit is itself an undoable command).
  void setProject(Project project, bool keepHistory = false);
  // Replace the finest-level parameters of `texels` (packed: texels.size() x
  // layout().size()). Used by undo commands and live fit updates.
  void setTexelParams(const QVector<int>& texels, const std::vector<double>& packed);
  void closeProject();

  // ---- Files ------------------------------------------------------------------
  // Opens a project file and its input (project().input). Throws InputError.
  void openProject(const QString& path);
  // The second half of openProject, after loadProject and installInput of
  // its input (the background open of MainWindow::openPathInBackground).
  void adoptProject(const QString& path, Project project);
  // Saves atomically (lobe::saveProject: temporary file, then rename). Throws.
  void saveProject(const QString& path);
  const QString& projectPath() const { return projectPath_; }
  bool isModified() const { return modified_; }
  void setModified(bool modified);
  QUndoStack* undoStack() { return &undo_; }

  // True while a fit runs: openInput/openProject/closeProject are refused.
  bool busy() const { return busy_; }
  void setBusy(bool busy);

  // ---- Picking and view state --------------------------------------------------
  int pickedTexel() const { return picked_; }  // -1: none
  void setPickedTexel(int texel);
  QRect selection() const { return selection_; }  // texel coordinates; empty: none
  void setSelection(const QRect& region);
  // Texels an edit applies to: the selection if any, else the picked texel.
  QVector<int> editTargets() const;

  int lightIndex() const { return light_; }
  int viewIndex() const { return view_; }
  void setPair(int lightIndex, int viewIndex);

  DisplayMode displayMode() const { return mode_; }
  void setDisplayMode(DisplayMode mode);
  double exposure() const { return exposure_; }  // stops
  double gamma() const { return gamma_; }
  double differenceGain() const { return differenceGain_; }  // the N of "difference x N"
  void setExposure(double stops);
  void setGamma(double gamma);
  void setDifferenceGain(double gain);

  // ---- The saved view (Project::studio["view"], docs/FORMATS.md) -----------
  // The picked texel, selection, pair, display settings and the preview's
  // camera: written into the project by saveProject, applied by openProject.
  nlohmann::json viewState() const;
  // Applies what fits the open input (an out-of-range texel or pair is
  // skipped); emits the usual signals, and cameraRestored with a camera.
  void applyViewState(const nlohmann::json& view);
  // The preview's orbit camera as eye, target, up (xyz each) and the field of
  // view: 10 numbers, empty until the preview reports one. No signal.
  const std::vector<float>& cameraState() const { return camera_; }
  void setCameraState(std::vector<float> eyeTargetUpFov) { camera_ = std::move(eyeTargetUpFov); }
  // E_err per finest-level texel kept with the project (Project::errorMap);
  // not an edit (no undo step, the modified flag stays).
  void setErrorMap(const QVector<float>& errors);

  // ---- fit/edit ----
  // Replaces the project (nullopt: none) and keeps the undo history, for undo
  // commands (ui/fit's "Fit"): setProject and closeProject clear the stack,
  // which must not happen inside one of its commands. The modified flag
  // follows the stack's clean state.
  void restoreProject(std::optional<Project> project) {
    keepLobeVisibilityFor(project ? project->settings.lobes : 0);
    project_ = std::move(project);
    emit projectChanged();
  }

 signals:
  void inputChanged();
  void projectChanged();
  void parametersChanged(const QVector<int>& texels);
  void pickedTexelChanged(int texel);
  void selectionChanged(const QRect& region);
  void pairChanged(int lightIndex, int viewIndex);
  void displayChanged();
  void modifiedChanged(bool modified);
  void busyChanged(bool busy);
  // applyViewState set cameraState() from a saved project.
  void cameraRestored();
  // A lobe was soloed, hidden or shown again.
  void lobeVisibilityChanged();

 private:
  void requireIdle(const char* what) const;
  // Solo and hide name lobes of the project's J: a project of another J clears them.
  void keepLobeVisibilityFor(int lobes);

  QString inputSpec_;
  std::shared_ptr<Pyramid> pyramid_;
  double inputMax_ = 0.0;
  std::optional<Project> project_;
  QString projectPath_;
  bool modified_ = false;
  bool busy_ = false;
  QUndoStack undo_;
  int picked_ = -1;
  QRect selection_;
  int light_ = 0, view_ = 0;
  DisplayMode mode_ = DisplayMode::Raw;
  double exposure_ = 0.0, gamma_ = 2.2, differenceGain_ = 4.0;
  std::vector<float> camera_;
  QSet<int> solo_, hidden_;
};

}  // namespace lobe::ui

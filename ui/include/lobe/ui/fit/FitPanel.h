#pragma once
// The fit dock panel: the fit's settings (J, Np, parameterization, the five
// smoothness betas of Eq. (15), passes, backend, threads), Start / Pause /
// Resume / Cancel, per-level progress bars and a live chart of the SE ratio
// (log axis) against fitting time that keeps earlier runs for comparison.
// Wiring: `new FitPanel(document)` and dock it; the fit runs in controller(),
// whose failed(QString) the main window shows in its error dialog and whose
// levelErrors feed an ErrorMapView (ErrorMapView::setController). Betas,
// passes and the hierarchy switch may be changed while paused: Resume applies
// them to the rest of the fit.

#include <QWidget>
#include <vector>

#include "lobe/ui/fit/FitController.h"

class QAction;
class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;

namespace lobe::ui {

class StudioDocument;
class FitChartView;

class FitPanel : public QWidget {
  Q_OBJECT

 public:
  explicit FitPanel(StudioDocument* document, QWidget* parent = nullptr);
  ~FitPanel() override;

  FitController* controller() const { return controller_; }
  // The settings the widgets show; throws InputError naming a bad field.
  FitRequest request() const;
  void setRequest(const FitRequest& request);
  // Pause (F6), Resume (F7) and Cancel (Shift+F5), enabled as the buttons are.
  QAction* pauseAction() const { return pauseAction_; }
  QAction* resumeAction() const { return resumeAction_; }
  QAction* cancelAction() const { return cancelAction_; }

 private:
  void startClicked();
  void resumeClicked();
  void onProgress(const FitProgress& p);
  void updateButtons();
  void resetProgress();
  void showOpenedProject();
  HierarchySettings hierarchyFromWidgets() const;

  StudioDocument* doc_;
  FitController* controller_;
  QSpinBox *lobes_, *variates_, *passes_, *finestPasses_, *threads_;
  QComboBox *param_, *backend_;
  QCheckBox* hierarchy_;
  QCheckBox* editable_;
  QLineEdit* beta_[5];
  QPushButton *start_, *pause_, *resume_, *cancel_, *clear_;
  QProgressBar *levelBar_, *texelBar_;
  QLabel *stage_, *timeLeft_, *status_;
  QAction *pauseAction_ = nullptr, *resumeAction_ = nullptr, *cancelAction_ = nullptr;
  FitChartView* chart_;
  QString tracedPath_;    // the opened project whose trace the chart shows
  int savedRuns_ = 1000;  // chart keys of saved traces, apart from the controller's runs
};

// Seconds left of a hierarchical fit at `elapsedSeconds`, taking each level's
// cost as proportional to its texel count (`levelTexels`, coarsest first):
// `level` is being fitted, `levelFraction` of it done. -1 before anything is.
double estimateSecondsLeft(const std::vector<double>& levelTexels, int level, double levelFraction,
                           double elapsedSeconds);

}  // namespace lobe::ui

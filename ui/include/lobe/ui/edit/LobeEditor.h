#pragma once
// The lobe editor: the picked texel's lobes (colour mu_j, centres xi_jn as
// theta/phi, bandwidths lambda_jn) and alphas (alpha_n1, alpha_n2 of Eq. 12)
// in editable tables, a slider for the current cell, the texel's SE ratio,
// and "Refit from here". Every edit is a QUndoCommand on the document's
// stack (slider and overlay drags merge into one step) and applies to the
// document's editTargets(): the selection as the same values or the same
// delta (the "Apply to selection" choice), else the picked texel.
// Wiring: `new LobeEditor(document)` and dock it; call installOverlay(view)
// for both HemisphereViews (or view->setOverlay(editor->overlay()) and
// repaint the view on overlayChanged()); setFitController(panel->controller())
// makes the refit run in the fit panel's controller, so its progress and
// failures show there (otherwise the editor runs its own and emits
// failed(QString) for the main window's error dialog).

#include <QPointer>
#include <QVector>
#include <QWidget>
#include <cstdint>
#include <memory>
#include <vector>

class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QTableWidget;
class QTableWidgetItem;

namespace lobe::ui {

class StudioDocument;
class FitController;
class HemisphereOverlay;
class HemisphereView;

class LobeEditor : public QWidget {
  Q_OBJECT

 public:
  // One editable number of a texel's parameter vector (ParameterLayout).
  struct Field {
    enum Kind { Mu, Theta, Phi, Lambda, Alpha } kind = Mu;
    int j = 0;  // lobe (Mu, Theta, Phi, Lambda)
    int n = 0;  // variate (Theta, Phi, Lambda, Alpha)
    int c = 0;  // channel (Mu) or alpha index 0/1 (Alpha)
  };
  enum class ApplyMode { SameValues, SameDelta };

  explicit LobeEditor(StudioDocument* document, QWidget* parent = nullptr);
  ~LobeEditor() override;

  HemisphereOverlay* overlay() const;
  void installOverlay(HemisphereView* view);
  void setFitController(FitController* controller);
  FitController* fitController() const;

  ApplyMode applyMode() const;
  // The texel the tables show: the picked one, else the selection's first; -1: none.
  int shownTexel() const;
  // The field's value in parameter vector x (degrees for Theta and Phi).
  static double value(int J, int Np, const double* x, Field f);
  // Sets it (a centre keeps its other angle and becomes a unit vector).
  static void setValue(int J, int Np, double* x, Field f, double v);

  // Applies (field, value) pairs to editTargets() as one undo command;
  // `session` != 0 merges with the previous command of the same session.
  void apply(const QVector<QPair<Field, double>>& edits, const QString& text,
             std::uint64_t session = 0);
  std::uint64_t newSession() { return ++sessions_; }
  // The lobe whose row is current (the overlay highlights its centres).
  int currentLobe() const;
  void setCurrentLobe(int j);
  // [lo, hi] of a field under the project's bounds (section 7.2).
  std::pair<double, double> range(Field f) const;

 signals:
  void overlayChanged();  // repaint the hemisphere views
  void failed(const QString& message);

 private:
  void refresh();
  void cellChanged(QTableWidgetItem* item);
  void currentFieldChanged(Field f);
  void sliderMoved(int position);
  void refitClicked();
  Field fieldAt(const QTableWidget* table, int row, int column) const;
  void updateEnabled();

  class Overlay;
  class Delegate;
  StudioDocument* doc_;
  std::unique_ptr<Overlay> overlay_;
  QPointer<FitController> controller_;
  FitController* ownController_;
  QLabel *texelLabel_, *seLabel_, *targetLabel_, *sliderLabel_, *constraintLabel_;
  QComboBox* applyMode_;
  QTableWidget *lobes_, *alphas_;
  QSlider* slider_;
  QPushButton* refit_;
  Field sliderField_;
  bool haveSliderField_ = false;
  bool updating_ = false;
  std::uint64_t sessions_ = 0, dragSession_ = 0;
};

}  // namespace lobe::ui

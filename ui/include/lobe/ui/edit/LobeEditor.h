#pragma once
// The lobe editor: the picked texel's lobes (colour mu_j, centres xi_jn as
// theta/phi, bandwidths lambda_jn) and alphas (alpha_n1, alpha_n2 of Eq. 12)
// in editable tables, a slider for the current cell, the texel's SE ratio,
// and "Refit from here". Every edit is a QUndoCommand on the document's
// stack (slider and overlay drags merge into one step) and applies to the
// document's editTargets(): the selection as the same values or the same
// delta (the "Apply to selection" choice), else the picked texel.
// Solo and Hide act on the current lobe's row: the views show it alone, or
// the model without it (StudioDocument::shownParams); view state, no undo step.
// Wiring: `new LobeEditor(document)` and dock it; call installOverlay(view)
// for both HemisphereViews (or view->setOverlay(editor->overlay()) and
// repaint the view on overlayChanged()); setFitController(panel->controller())
// makes the refit run in the fit panel's controller, so its progress and
// failures show there (otherwise the editor runs its own and emits
// failed(QString) for the main window's error dialog).

#include <QPointer>
#include <QRectF>
#include <QString>
#include <QVector>
#include <QWidget>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

class QColor;
class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QTableWidget;
class QTableWidgetItem;
class QToolButton;

namespace lobe::ui {

class StudioDocument;
class FitController;
class HemisphereOverlay;
class HemisphereMapping;
class HemisphereView;
class LobeCrossSection;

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
  // The colour picker on lobe j's swatch (a double-click), one undoable edit.
  // mu_j is HDR (it may exceed 1): the dialog sets its chroma at the lobe's
  // intensity I = max_c |mu_jc| (the input's max for a lobe at 0). It opens on
  // mu_j / I as the swatch encodes it (gamma 2.2), and a picked colour c gives
  // mu_j = I decode(c): white keeps I in every channel, a darker colour dims
  // the lobe. Intensity alone: the R, G, B cells and the slider.
  void pickColour(int j);
  static double intensity(const double* mu, double fallback);
  static QColor chroma(const double* mu, double intensity);
  static std::array<double, 3> muOfChroma(const QColor& c, double intensity);
  // Where the overlay draws the handles' labels "j.n" on a disc of mapping m:
  // laid out (LabelLayout.h) so that no two overlap and none covers a handle,
  // the current lobe's first; detached ones get a leader line, and a label
  // with no free place is left out (only the labels shown are returned).
  struct HandleLabel {
    int j = 0, n = 0;
    QPointF anchor;  // the handle
    QRectF box;      // its label
    QString text;
    bool detached = false;
  };
  QVector<HandleLabel> handleLabels(const HemisphereMapping& m) const;
  // [lo, hi] of a field under the project's bounds (section 7.2).
  std::pair<double, double> range(Field f) const;

 signals:
  void overlayChanged();  // repaint the hemisphere views
  void failed(const QString& message);

 private:
  void refresh();
  void refreshSeRatio();
  void cellChanged(QTableWidgetItem* item);
  void currentFieldChanged(Field f);
  void sliderMoved(int position);
  void refitClicked();
  Field fieldAt(const QTableWidget* table, int row, int column) const;
  void updateEnabled();
  void syncLobeButtons();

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
  QToolButton *solo_, *hide_, *showAll_;
  QLabel* visibilityLabel_;
  LobeCrossSection* crossSection_;
  // The SE ratio of texel seTexel_ before the last edit (session seSession_).
  double seBefore_ = 0.0;
  int seTexel_ = -1, seIndex_ = -1;  // seIndex_: the undo index after that edit
  std::uint64_t seSession_ = 0;
  Field sliderField_;
  bool haveSliderField_ = false;
  bool updating_ = false;
  std::uint64_t sessions_ = 0, dragSession_ = 0;
};

}  // namespace lobe::ui

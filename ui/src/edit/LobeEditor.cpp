#include "lobe/ui/edit/LobeEditor.h"

#include <QColorDialog>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFontMetricsF>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QPushButton>
#include <QSlider>
#include <QStyledItemDelegate>
#include <QTableWidget>
#include <QToolButton>
#include <QUndoStack>
#include <QVBoxLayout>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include "edit/EditCommands.h"
#include "edit/LobeCrossSection.h"
#include "lobe/model/ParameterLayout.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/views/HemisphereOverlay.h"
#include "lobe/ui/views/HemisphereView.h"
#include "lobe/ui/views/LabelLayout.h"

namespace lobe::ui {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
constexpr int kSliderSteps = 1000;
// The lobe table's columns: a swatch, R, G, B, then theta, phi, lambda per variate.
constexpr int kMuColumns = 4;
constexpr int kVariateColumns = 3;

Eigen::Vector3d unitCentre(const ParameterLayout& L, const double* x, int j, int n) {
  const double* xi = x + L.xi(j, n);
  const Eigen::Vector3d v(xi[0], xi[1], xi[2]);
  const double len = v.norm();
  // A zero centre (never produced by the fitter) reads as the pole.
  return len > 0 ? Eigen::Vector3d(v / len) : Eigen::Vector3d(0, 0, 1);
}

// Where a centre's handle is drawn: the centre itself, or for one below the
// horizon the rim point above it, so that every handle is on the disc.
Eigen::Vector3d handleDirection(const ParameterLayout& L, const double* x, int j, int n) {
  const Eigen::Vector3d w = unitCentre(L, x, j, n);
  if (w.z() >= 0.0) return w;
  const Eigen::Vector3d rim(w.x(), w.y(), 0.0);
  return rim.norm() > 0 ? Eigen::Vector3d(rim.normalized()) : Eigen::Vector3d(1, 0, 0);
}

// Display colour of mu_j: linear RGB clamped to [0, 1] and gamma-encoded (2.2).
QColor swatch(const double* mu, double scale) {
  auto enc = [&](double v) {
    return int(std::round(255.0 * std::pow(std::clamp(v * scale, 0.0, 1.0), 1.0 / 2.2)));
  };
  return QColor(enc(mu[0]), enc(mu[1]), enc(mu[2]));
}

// The inverse of swatch's encoding for one 8-bit channel.
double linearOf(int channel) {
  return std::pow(channel / 255.0, 2.2);
}

}  // namespace

// ---- The spin-box delegate of both tables ------------------------------------

class LobeEditor::Delegate : public QStyledItemDelegate {
 public:
  Delegate(LobeEditor* editor, const QTableWidget* table)
      : QStyledItemDelegate(editor), editor_(editor), table_(table) {}

  QWidget* createEditor(QWidget* parent, const QStyleOptionViewItem&,
                        const QModelIndex& index) const override {
    const Field f = editor_->fieldAt(table_, index.row(), index.column());
    const auto [lo, hi] = editor_->range(f);
    auto* box = new QDoubleSpinBox(parent);
    box->setObjectName("cellEditor");
    box->setDecimals(f.kind == Field::Theta || f.kind == Field::Phi ? 2 : 5);
    box->setRange(lo, hi);
    box->setSingleStep(f.kind == Field::Theta || f.kind == Field::Phi ? 1.0
                       : f.kind == Field::Lambda                      ? 0.5
                                                                      : 0.01);
    box->setFrame(false);
    return box;
  }

 private:
  LobeEditor* editor_;
  const QTableWidget* table_;
};

// ---- The hemisphere overlay: lobe centres ------------------------------------

class LobeEditor::Overlay : public HemisphereOverlay {
 public:
  explicit Overlay(LobeEditor* editor) : e_(editor) {}

  void paint(QPainter& p, const HemisphereMapping& m) override {
    StudioDocument* doc = e_->doc_;
    const int t = e_->shownTexel();
    if (!doc->hasProject() || t < 0) return;
    const ParameterLayout L = doc->layout();
    const std::vector<double> x = doc->texelParams(t);
    const double scale = doc->inputMax() > 0 ? 1.0 / doc->inputMax() : 1.0;
    p.save();
    p.setRenderHint(QPainter::Antialiasing);
    // Handles and labels stay on the disc (and a handle's width around it): a
    // centre below the horizon is drawn hollow on the rim, where it points.
    QPainterPath disc;
    disc.addEllipse(m.centre(), m.radiusPx() + 8.0, m.radiusPx() + 8.0);
    p.setClipPath(disc);
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n) {
        const bool below = unitCentre(L, x.data(), j, n).z() < 0.0;
        const QPointF c = m.toPixel(handleDirection(L, x.data(), j, n));
        const bool current = j == e_->currentLobe();
        // Lobes that solo or hide leave out of the views are drawn faded.
        p.setOpacity(doc->lobeShown(j) ? 1.0 : 0.35);
        // The lobe's angular width: G = exp(lambda (cos d - 1)) ~ exp(-lambda d^2 / 2)
        // (Eq. 1), so one standard deviation is 1 / sqrt(lambda) radians.
        const double lambda = x[std::size_t(L.lambda(j, n))];
        if (lambda > 0) {
          const double sigma = 1.0 / std::sqrt(lambda);
          const double r = std::min(sigma, kPi) / (0.5 * kPi) * m.radiusPx();
          p.setPen(QPen(current ? QColor(255, 255, 255, 200) : QColor(255, 255, 255, 90), 1.0,
                        Qt::DashLine));
          p.setBrush(Qt::NoBrush);
          p.drawEllipse(c, r, r);
        }
        p.setPen(QPen(current ? Qt::white
                      : below ? QColor(255, 120, 120)
                              : Qt::black,
                      current ? 2.0 : 1.0, below ? Qt::DotLine : Qt::SolidLine));
        p.setBrush(below ? QBrush(Qt::NoBrush) : QBrush(swatch(x.data() + L.mu(j, 0), scale)));
        const double r = current ? 6.0 : 4.5;
        p.drawEllipse(c, r, r);
      }
    // The labels, laid out so that close handles' labels do not pile up.
    p.setFont(QFont());
    for (const HandleLabel& h : e_->handleLabels(m)) {
      p.setOpacity(doc->lobeShown(h.j) ? 1.0 : 0.35);
      if (h.detached) {
        p.setPen(QPen(QColor(255, 255, 255, 120), 0.8));
        const QPointF to(std::clamp(h.anchor.x(), h.box.left(), h.box.right()),
                         std::clamp(h.anchor.y(), h.box.top(), h.box.bottom()));
        p.drawLine(h.anchor, to);
      }
      p.setPen(Qt::white);
      p.drawText(h.box, Qt::AlignCenter, h.text);
    }
    p.restore();
  }

  bool mousePress(QMouseEvent* ev, const HemisphereMapping& m) override {
    if (ev->button() != Qt::LeftButton || !hit(ev->position(), m, dragJ_, dragN_)) return false;
    dragSession_ = e_->newSession();
    e_->setCurrentLobe(dragJ_);
    return true;
  }

  bool mouseMove(QMouseEvent* ev, const HemisphereMapping& m) override {
    if (dragJ_ < 0) return false;
    moveCentre(dragJ_, dragN_, m.toDirection(ev->position()), dragSession_);
    return true;
  }

  bool mouseRelease(QMouseEvent* ev, const HemisphereMapping& m) override {
    if (dragJ_ < 0) return false;
    moveCentre(dragJ_, dragN_, m.toDirection(ev->position()), dragSession_);
    dragJ_ = dragN_ = -1;
    return true;
  }

  // The wheel over a centre changes its bandwidth: half a unit of lambda per
  // notch; a run of notches on one centre is one undo step.
  bool wheel(QWheelEvent* ev, const HemisphereMapping& m) override {
    int j = -1, n = -1;
    if (!hit(ev->position(), m, j, n)) return false;
    StudioDocument* doc = e_->doc_;
    const std::vector<double> x = doc->texelParams(e_->shownTexel());
    const ParameterLayout L = doc->layout();
    const Field f{Field::Lambda, j, n, 0};
    const double notches = ev->angleDelta().y() / 120.0;
    if (j != wheelJ_ || n != wheelN_ || doc->undoStack()->index() != wheelIndex_)
      wheelSession_ = e_->newSession();
    wheelJ_ = j;
    wheelN_ = n;
    e_->apply({{f, LobeEditor::value(L.J, L.Np, x.data(), f) + 0.5 * notches}},
              QObject::tr("Bandwidth of lobe %1.%2").arg(j + 1).arg(n + 1), wheelSession_);
    wheelIndex_ = doc->undoStack()->index();
    return true;
  }

 private:
  bool hit(const QPointF& px, const HemisphereMapping& m, int& j, int& n) const {
    StudioDocument* doc = e_->doc_;
    const int t = e_->shownTexel();
    if (!doc->hasProject() || t < 0 || doc->busy()) return false;
    const ParameterLayout L = doc->layout();
    const std::vector<double> x = doc->texelParams(t);
    double best = 10.0;  // pixels: a little more than the marker
    j = n = -1;
    for (int a = 0; a < L.J; ++a)
      for (int b = 0; b < L.Np; ++b) {
        const QPointF d = m.toPixel(handleDirection(L, x.data(), a, b)) - px;
        const double dist = std::hypot(d.x(), d.y());
        if (dist < best) {
          best = dist;
          j = a;
          n = b;
        }
      }
    return j >= 0;
  }

  void moveCentre(int j, int n, const Eigen::Vector3d& w, std::uint64_t session) {
    const double theta = std::acos(std::clamp(w.z(), -1.0, 1.0)) * kDeg;
    const double phi = std::atan2(w.y(), w.x()) * kDeg;
    e_->apply({{Field{Field::Theta, j, n, 0}, theta}, {Field{Field::Phi, j, n, 0}, phi}},
              QObject::tr("Move centre of lobe %1.%2").arg(j + 1).arg(n + 1), session);
  }

  LobeEditor* e_;
  int dragJ_ = -1, dragN_ = -1;
  std::uint64_t dragSession_ = 0;
  int wheelJ_ = -1, wheelN_ = -1, wheelIndex_ = -1;
  std::uint64_t wheelSession_ = 0;
};

// ---- The editor ---------------------------------------------------------------

LobeEditor::LobeEditor(StudioDocument* document, QWidget* parent)
    : QWidget(parent),
      doc_(document),
      overlay_(std::make_unique<Overlay>(this)),
      ownController_(new FitController(document, this)) {
  controller_ = ownController_;
  texelLabel_ = new QLabel;
  texelLabel_->setObjectName("texelLabel");
  seLabel_ = new QLabel;
  seLabel_->setObjectName("seLabel");
  targetLabel_ = new QLabel;
  targetLabel_->setObjectName("targetLabel");
  targetLabel_->setWordWrap(true);
  constraintLabel_ = new QLabel;
  constraintLabel_->setObjectName("constraintLabel");
  constraintLabel_->setWordWrap(true);
  applyMode_ = new QComboBox;
  applyMode_->setObjectName("applyMode");
  applyMode_->addItem(tr("the same values"));
  applyMode_->addItem(tr("the same change (delta)"));
  applyMode_->setToolTip(
      tr("With a selection: every selected texel gets the value typed here, or the "
         "shown texel's change added to its own value"));

  lobes_ = new QTableWidget;
  lobes_->setObjectName("lobeTable");
  lobes_->setItemDelegate(new Delegate(this, lobes_));
  lobes_->verticalHeader()->setDefaultSectionSize(22);
  alphas_ = new QTableWidget;
  alphas_->setObjectName("alphaTable");
  alphas_->setItemDelegate(new Delegate(this, alphas_));
  alphas_->setColumnCount(2);
  alphas_->setHorizontalHeaderLabels({tr("alpha 1 (l)"), tr("alpha 2 (v)")});
  alphas_->setMaximumHeight(120);

  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName("paramSlider");
  slider_->setRange(0, kSliderSteps);
  sliderLabel_ = new QLabel(tr("Pick a cell to drag its value"));
  sliderLabel_->setObjectName("sliderLabel");
  const auto toggle = [this](const char* name, const QString& text, const QString& tip) {
    auto* b = new QToolButton;
    b->setObjectName(name);
    b->setText(text);
    b->setToolTip(tip);
    b->setCheckable(true);
    return b;
  };
  solo_ = toggle("soloLobe", tr("Solo"),
                 tr("Show the current lobe's contribution alone in every view (more than one "
                    "lobe can be soloed); not an edit"));
  hide_ = toggle("hideLobe", tr("Hide"),
                 tr("Show the model without the current lobe in every view; not an edit"));
  showAll_ = new QToolButton;
  showAll_->setObjectName("showEveryLobe");
  showAll_->setText(tr("Show all"));
  showAll_->setToolTip(tr("Clear every solo and hide"));
  visibilityLabel_ = new QLabel;
  visibilityLabel_->setObjectName("visibilityLabel");
  visibilityLabel_->setWordWrap(true);
  crossSection_ = new LobeCrossSection;
  crossSection_->setObjectName("crossSection");
  refit_ = new QPushButton(tr("Refit from here"));
  refit_->setObjectName("refit");
  refit_->setToolTip(tr("Optimise the edited texels from their current parameters (undoable)"));

  auto* head = new QFormLayout;
  head->addRow(tr("Texel"), texelLabel_);
  head->addRow(tr("SE ratio"), seLabel_);
  head->addRow(tr("Apply to selection as"), applyMode_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(head);
  layout->addWidget(targetLabel_);
  layout->addWidget(constraintLabel_);
  layout->addWidget(
      new QLabel(tr("Lobes: colour mu, centres xi (theta, phi in degrees), "
                    "bandwidths lambda")));
  layout->addWidget(lobes_, 1);
  auto* visibility = new QHBoxLayout;
  visibility->addWidget(new QLabel(tr("Current lobe:")));
  visibility->addWidget(solo_);
  visibility->addWidget(hide_);
  visibility->addWidget(showAll_);
  visibility->addStretch(1);
  layout->addLayout(visibility);
  layout->addWidget(visibilityLabel_);
  layout->addWidget(crossSection_, 1);
  layout->addWidget(new QLabel(tr("Parameterization psi_n = alpha_1 l + alpha_2 v (Eq. 12)")));
  layout->addWidget(alphas_);
  layout->addWidget(sliderLabel_);
  layout->addWidget(slider_);
  layout->addWidget(refit_);

  connect(lobes_, &QTableWidget::itemChanged, this, &LobeEditor::cellChanged);
  connect(alphas_, &QTableWidget::itemChanged, this, &LobeEditor::cellChanged);
  for (QTableWidget* t : {lobes_, alphas_})
    connect(t, &QTableWidget::currentCellChanged, this, [this, t](int row, int column) {
      if (updating_ || row < 0 || column < 0) return;
      if (t == lobes_ && column == 0) {  // the swatch: the lobe only
        setCurrentLobe(row);
        return;
      }
      currentFieldChanged(fieldAt(t, row, column));  // refresh() follows the row
      if (t == lobes_) emit overlayChanged();
    });
  lobes_->setToolTip(tr("Double-click a colour swatch to pick the lobe's colour"));
  connect(lobes_, &QTableWidget::cellDoubleClicked, this, [this](int row, int column) {
    if (column == 0) pickColour(row);
  });
  connect(solo_, &QToolButton::toggled, this, [this](bool on) {
    if (!updating_ && currentLobe() >= 0) doc_->setLobeSoloed(currentLobe(), on);
  });
  connect(hide_, &QToolButton::toggled, this, [this](bool on) {
    if (!updating_ && currentLobe() >= 0) doc_->setLobeHidden(currentLobe(), on);
  });
  connect(showAll_, &QToolButton::clicked, doc_, &StudioDocument::showEveryLobe);
  connect(doc_, &StudioDocument::lobeVisibilityChanged, this, &LobeEditor::refresh);
  // Undo and redo change parameters before the stack's index: the SE ratio's
  // "before the edit" follows the index.
  connect(doc_->undoStack(), &QUndoStack::indexChanged, this, &LobeEditor::refreshSeRatio);
  connect(slider_, &QSlider::sliderPressed, this, [this] { dragSession_ = newSession(); });
  connect(slider_, &QSlider::valueChanged, this, &LobeEditor::sliderMoved);
  connect(refit_, &QPushButton::clicked, this, &LobeEditor::refitClicked);
  connect(applyMode_, &QComboBox::currentIndexChanged, this, &LobeEditor::refresh);
  connect(ownController_, &FitController::failed, this, &LobeEditor::failed);

  connect(doc_, &StudioDocument::projectChanged, this, &LobeEditor::refresh);
  connect(doc_, &StudioDocument::pickedTexelChanged, this, &LobeEditor::refresh);
  connect(doc_, &StudioDocument::selectionChanged, this, &LobeEditor::refresh);
  connect(doc_, &StudioDocument::inputChanged, this, &LobeEditor::refresh);
  connect(doc_, &StudioDocument::busyChanged, this, &LobeEditor::updateEnabled);
  connect(doc_, &StudioDocument::parametersChanged, this, [this](const QVector<int>& texels) {
    if (texels.contains(shownTexel())) refresh();
  });
  refresh();
}

LobeEditor::~LobeEditor() = default;

QVector<LobeEditor::HandleLabel> LobeEditor::handleLabels(const HemisphereMapping& m) const {
  QVector<HandleLabel> labels;
  const int t = shownTexel();
  if (!doc_->hasProject() || t < 0) return labels;
  const ParameterLayout L = doc_->layout();
  const std::vector<double> x = doc_->texelParams(t);
  const QFontMetricsF fm{QFont()};
  std::vector<QPointF> anchors;
  std::vector<QSizeF> sizes;
  // The current lobe's labels first: they get the places nearest their handles.
  std::vector<int> order;
  if (currentLobe() >= 0 && currentLobe() < L.J) order.push_back(currentLobe());
  for (int j = 0; j < L.J; ++j)
    if (j != currentLobe()) order.push_back(j);
  for (int j : order)
    for (int n = 0; n < L.Np; ++n) {
      HandleLabel h;
      h.j = j;
      h.n = n;
      h.anchor = m.toPixel(handleDirection(L, x.data(), j, n));
      h.text = QString("%1.%2").arg(j + 1).arg(n + 1) +
               (unitCentre(L, x.data(), j, n).z() < 0.0 ? "\u2193" : "");
      anchors.push_back(h.anchor);
      sizes.push_back(QSizeF(fm.horizontalAdvance(h.text) + 2, fm.height()));
      labels.push_back(h);
    }
  // Inside the overlay's clip (the disc and 8 px), clear of the 6 px handles.
  const std::vector<LabelPlacement> placed =
      layoutLabels(anchors, sizes, m.centre(), m.radiusPx() + 8.0, 6.0);
  // A label with no free place is left out rather than drawn over others (on
  // the slice view's small discs 24 handles do not all fit); the current
  // lobe's come first and are always kept.
  QVector<HandleLabel> shown;
  for (qsizetype i = 0; i < labels.size(); ++i) {
    if (placed[std::size_t(i)].crowded && labels[i].j != currentLobe()) continue;
    labels[i].box = placed[std::size_t(i)].box;
    labels[i].detached = placed[std::size_t(i)].detached;
    shown.push_back(labels[i]);
  }
  return shown;
}

HemisphereOverlay* LobeEditor::overlay() const {
  return overlay_.get();
}

void LobeEditor::installOverlay(HemisphereView* view) {
  view->setOverlay(overlay_.get());
  connect(this, &LobeEditor::overlayChanged, view, qOverload<>(&QWidget::update));
}

void LobeEditor::setFitController(FitController* controller) {
  controller_ = controller ? controller : ownController_;
}

FitController* LobeEditor::fitController() const {
  return controller_;
}

LobeEditor::ApplyMode LobeEditor::applyMode() const {
  return applyMode_->currentIndex() == 1 ? ApplyMode::SameDelta : ApplyMode::SameValues;
}

int LobeEditor::shownTexel() const {
  if (!doc_->hasInput()) return -1;
  // The table shows a texel that the edits change: the picked one if it is in
  // the selection, else the selection's first (top-left).
  const QVector<int> t = doc_->editTargets();
  if (doc_->pickedTexel() >= 0 && (t.isEmpty() || t.contains(doc_->pickedTexel())))
    return doc_->pickedTexel();
  return t.isEmpty() ? -1 : t.front();
}

double LobeEditor::value(int J, int Np, const double* x, Field f) {
  const ParameterLayout L{J, Np};
  switch (f.kind) {
    case Field::Mu:
      return x[L.mu(f.j, f.c)];
    case Field::Theta:
      return std::acos(std::clamp(unitCentre(L, x, f.j, f.n).z(), -1.0, 1.0)) * kDeg;
    case Field::Phi: {
      const Eigen::Vector3d w = unitCentre(L, x, f.j, f.n);
      return std::atan2(w.y(), w.x()) * kDeg;
    }
    case Field::Lambda:
      return x[L.lambda(f.j, f.n)];
    case Field::Alpha:
      return x[L.alpha(f.n, f.c)];
  }
  return 0.0;
}

void LobeEditor::setValue(int J, int Np, double* x, Field f, double v) {
  const ParameterLayout L{J, Np};
  switch (f.kind) {
    case Field::Mu:
      x[L.mu(f.j, f.c)] = v;
      return;
    case Field::Theta:
    case Field::Phi: {
      double theta = value(J, Np, x, {Field::Theta, f.j, f.n, 0}) / kDeg;
      double phi = value(J, Np, x, {Field::Phi, f.j, f.n, 0}) / kDeg;
      (f.kind == Field::Theta ? theta : phi) = v / kDeg;
      double* xi = x + L.xi(f.j, f.n);
      xi[0] = std::sin(theta) * std::cos(phi);
      xi[1] = std::sin(theta) * std::sin(phi);
      xi[2] = std::cos(theta);
      return;
    }
    case Field::Lambda:
      x[L.lambda(f.j, f.n)] = v;
      return;
    case Field::Alpha:
      x[L.alpha(f.n, f.c)] = v;
      return;
  }
}

double LobeEditor::intensity(const double* mu, double fallback) {
  const double i = std::max({std::abs(mu[0]), std::abs(mu[1]), std::abs(mu[2])});
  return i > 0 ? i : fallback;
}

QColor LobeEditor::chroma(const double* mu, double intensity) {
  return swatch(mu, 1.0 / intensity);
}

std::array<double, 3> LobeEditor::muOfChroma(const QColor& c, double intensity) {
  return {intensity * linearOf(c.red()), intensity * linearOf(c.green()),
          intensity * linearOf(c.blue())};
}

void LobeEditor::pickColour(int j) {
  const int t = shownTexel();
  if (!doc_->hasProject() || doc_->busy() || t < 0 || j < 0 || j >= doc_->layout().J) return;
  const ParameterLayout L = doc_->layout();
  const std::vector<double> x = doc_->texelParams(t);
  const double* mu = x.data() + L.mu(j, 0);
  const double i = intensity(mu, std::max(doc_->inputMax(), 1e-6));
  QColorDialog dialog(chroma(mu, i), this);
  dialog.setObjectName("lobeColourDialog");
  dialog.setOption(QColorDialog::DontUseNativeDialog);
  dialog.setWindowTitle(tr("Colour of lobe %1 (at its intensity %2; a darker colour dims it)")
                            .arg(j + 1)
                            .arg(i, 0, 'g', 4));
  if (dialog.exec() != QDialog::Accepted) return;
  const std::array<double, 3> m = muOfChroma(dialog.selectedColor(), i);
  apply({{Field{Field::Mu, j, 0, 0}, m[0]},
         {Field{Field::Mu, j, 0, 1}, m[1]},
         {Field{Field::Mu, j, 0, 2}, m[2]}},
        tr("Colour of lobe %1").arg(j + 1));
}

std::pair<double, double> LobeEditor::range(Field f) const {
  if (!doc_->hasProject()) return {-1e9, 1e9};
  const FitSettings& s = doc_->project().settings;
  switch (f.kind) {
    case Field::Mu: {
      // Section 7.2: |mu| <= b_max (scaled as the fitter scales it).
      const double b = s.muBoundScale * std::max(doc_->inputMax(), 1e-6);
      return {s.muLower(b), b};
    }
    case Field::Theta:
      return {0.0, s.editable ? 90.0 : 180.0};
    case Field::Phi:
      return {-180.0, 180.0};
    case Field::Lambda:
      return {s.lambdaLower(), s.lambdaMax};
    case Field::Alpha:
      return {-s.alphaBound, s.alphaBound};
  }
  return {0.0, 1.0};
}

LobeEditor::Field LobeEditor::fieldAt(const QTableWidget* table, int row, int column) const {
  if (table == alphas_) return {Field::Alpha, 0, row, column};
  if (column < kMuColumns) return {Field::Mu, row, 0, std::max(0, column - 1)};
  const int n = (column - kMuColumns) / kVariateColumns;
  const int k = (column - kMuColumns) % kVariateColumns;
  return {k == 0 ? Field::Theta : k == 1 ? Field::Phi : Field::Lambda, row, n, 0};
}

int LobeEditor::currentLobe() const {
  return lobes_->currentRow();
}

void LobeEditor::setCurrentLobe(int j) {
  if (j != lobes_->currentRow()) {
    const bool was = updating_;
    updating_ = true;
    lobes_->setCurrentCell(j, std::max(0, lobes_->currentColumn()));
    updating_ = was;
  }
  syncLobeButtons();
  if (doc_->hasProject() && shownTexel() >= 0)
    crossSection_->setLobe(doc_->layout(), doc_->texelParams(shownTexel()), currentLobe());
  emit overlayChanged();
}

void LobeEditor::syncLobeButtons() {
  const bool was = updating_;
  updating_ = true;
  const int j = currentLobe();
  // Solo and hide are view state: they work while a fit runs too.
  solo_->setEnabled(doc_->hasProject() && j >= 0);
  hide_->setEnabled(doc_->hasProject() && j >= 0);
  showAll_->setEnabled(doc_->hasProject() && !doc_->showsEveryLobe());
  solo_->setChecked(j >= 0 && doc_->lobeSoloed(j));
  hide_->setChecked(j >= 0 && doc_->lobeHidden(j));
  updating_ = was;
}

void LobeEditor::apply(const QVector<QPair<Field, double>>& edits, const QString& text,
                       std::uint64_t session) {
  if (!doc_->hasProject() || doc_->busy()) return;
  const QVector<int> targets = doc_->editTargets();
  const int ref = shownTexel();
  if (targets.isEmpty() || ref < 0) return;
  const ParameterLayout L = doc_->layout();
  const std::vector<double> xr = doc_->texelParams(ref);
  const bool delta = applyMode() == ApplyMode::SameDelta;
  std::vector<double> before, after;
  for (int t : targets) {
    std::vector<double> x = doc_->texelParams(t);
    before.insert(before.end(), x.begin(), x.end());
    for (const auto& [f, v] : edits) {
      double nv = delta && t != ref
                      ? value(L.J, L.Np, x.data(), f) + (v - value(L.J, L.Np, xr.data(), f))
                      : v;
      const auto [lo, hi] = range(f);
      nv = f.kind == Field::Phi ? std::remainder(nv, 360.0) : std::clamp(nv, lo, hi);
      setValue(L.J, L.Np, x.data(), f, nv);
    }
    after.insert(after.end(), x.begin(), x.end());
  }
  if (before == after) {
    refresh();  // a typed value that changed nothing shows the stored one again
    return;
  }
  // The SE ratio before this edit (a drag's: before the whole drag), for its effect.
  if (session == 0 || session != seSession_ || seTexel_ != ref) {
    seBefore_ = doc_->texelSeRatioPercent(ref);
    seTexel_ = ref;
  }
  seSession_ = session;
  doc_->undoStack()->push(
      new SetParamsCommand(doc_, targets, std::move(before), std::move(after), text, session));
  seIndex_ = doc_->undoStack()->index();
  refreshSeRatio();  // with the edit's change (the push refreshed before seIndex_ was set)
  emit overlayChanged();
}

void LobeEditor::cellChanged(QTableWidgetItem* item) {
  if (updating_) return;
  bool ok = false;
  const double v = item->data(Qt::EditRole).toDouble(&ok);
  if (!ok) {
    refresh();
    return;
  }
  const Field f = fieldAt(item->tableWidget(), item->row(), item->column());
  static const char* const kNames[] = {"colour", "centre theta", "centre phi", "bandwidth",
                                       "alpha"};
  apply({{f, v}}, tr("Edit %1 of lobe %2").arg(kNames[f.kind]).arg(f.j + 1));
}

void LobeEditor::currentFieldChanged(Field f) {
  sliderField_ = f;
  haveSliderField_ = true;
  refresh();
}

void LobeEditor::sliderMoved(int position) {
  if (updating_ || !haveSliderField_) return;
  const auto [lo, hi] = range(sliderField_);
  const double v = lo + (hi - lo) * double(position) / kSliderSteps;
  // A drag (press to release) is one undo step; keyboard steps are one each.
  apply({{sliderField_, v}}, tr("Drag %1").arg(sliderLabel_->text()),
        slider_->isSliderDown() ? dragSession_ : 0);
}

void LobeEditor::refitClicked() {
  if (!controller_) return;
  controller_->refine(doc_->editTargets(), "cpu");
}

void LobeEditor::updateEnabled() {
  const bool ok = doc_->hasProject() && shownTexel() >= 0 && !doc_->busy();
  lobes_->setEnabled(ok);
  alphas_->setEnabled(ok);
  slider_->setEnabled(ok && haveSliderField_);
  refit_->setEnabled(ok);
  applyMode_->setEnabled(ok);
  syncLobeButtons();
}

void LobeEditor::refreshSeRatio() {
  const int t = shownTexel();
  if (!doc_->hasProject() || t < 0) return;
  // The edit's effect as it happens: the change from before the last edit (a
  // drag's from before the drag) of this texel, while that edit is the undo
  // stack's last done step.
  const double se = doc_->texelSeRatioPercent(t);
  const bool effect = seTexel_ == t && doc_->undoStack()->index() == seIndex_;
  seLabel_->setText(effect ? tr("%1 %   (%2%3 from %4 % before the edit)")
                                 .arg(se, 0, 'f', 4)
                                 .arg(se >= seBefore_ ? "+" : "\u2212")
                                 .arg(std::abs(se - seBefore_), 0, 'f', 4)
                                 .arg(seBefore_, 0, 'f', 4)
                           : QString("%1 %").arg(se, 0, 'f', 4));
}

void LobeEditor::refresh() {
  const bool was = updating_;
  updating_ = true;
  const int t = shownTexel();
  if (!doc_->hasProject() || t < 0) {
    lobes_->setRowCount(0);
    alphas_->setRowCount(0);
    texelLabel_->setText(doc_->hasProject() ? tr("pick a texel") : tr("no fitted project"));
    seLabel_->clear();
    targetLabel_->clear();
    visibilityLabel_->clear();
    crossSection_->setLobe(ParameterLayout{}, {}, -1);
    constraintLabel_->clear();
    updating_ = was;
    updateEnabled();
    emit overlayChanged();
    return;
  }
  const ParameterLayout L = doc_->layout();
  const std::vector<double> x = doc_->texelParams(t);
  const double scale = doc_->inputMax() > 0 ? 1.0 / doc_->inputMax() : 1.0;
  const int columns = kMuColumns + kVariateColumns * L.Np;
  if (lobes_->rowCount() != L.J || lobes_->columnCount() != columns) {
    lobes_->setRowCount(L.J);
    lobes_->setColumnCount(columns);
    QStringList headers = {tr("colour"), "R", "G", "B"};
    for (int n = 0; n < L.Np; ++n)
      headers << QString("theta %1").arg(n + 1) << QString("phi %1").arg(n + 1)
              << QString("lambda %1").arg(n + 1);
    lobes_->setHorizontalHeaderLabels(headers);
    for (int j = 0; j < L.J; ++j)
      for (int c = 0; c < columns; ++c) lobes_->setItem(j, c, new QTableWidgetItem);
    alphas_->setRowCount(L.Np);
    for (int n = 0; n < L.Np; ++n)
      for (int i = 0; i < 2; ++i) alphas_->setItem(n, i, new QTableWidgetItem);
    haveSliderField_ = false;
  }
  for (int j = 0; j < L.J; ++j) {
    QTableWidgetItem* sw = lobes_->item(j, 0);
    sw->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
    const QColor colour = swatch(x.data() + L.mu(j, 0), scale);
    sw->setBackground(colour);
    sw->setForeground(colour.lightnessF() < 0.5 ? Qt::white : Qt::black);
    // The swatch marks a soloed (S) or hidden (H) lobe; one not shown is struck out.
    sw->setText(QString::number(j + 1) + (doc_->lobeSoloed(j) ? " S" : "") +
                (doc_->lobeHidden(j) ? " H" : ""));
    QFont font = sw->font();
    font.setStrikeOut(!doc_->lobeShown(j));
    sw->setFont(font);
    for (int c = 1; c < columns; ++c)
      lobes_->item(j, c)->setData(Qt::EditRole, value(L.J, L.Np, x.data(), fieldAt(lobes_, j, c)));
  }
  const bool fixed = doc_->project().settings.parameterization == Parameterization::Fixed;
  for (int n = 0; n < L.Np; ++n)
    for (int i = 0; i < 2; ++i) {
      QTableWidgetItem* it = alphas_->item(n, i);
      it->setData(Qt::EditRole, x[std::size_t(L.alpha(n, i))]);
      // A fixed parameterization keeps its alphas (section 6.2).
      it->setFlags(fixed ? Qt::ItemIsEnabled | Qt::ItemIsSelectable
                         : Qt::ItemIsEnabled | Qt::ItemIsSelectable | Qt::ItemIsEditable);
    }
  const int W = doc_->width();
  texelLabel_->setText(tr("(%1, %2)").arg(t % W).arg(t / W));
  refreshSeRatio();
  crossSection_->setLobe(L, x, currentLobe());
  constraintLabel_->setText(
      doc_->project().settings.editable
          ? tr("Editable fit: colours >= 0, bandwidths >= %1, centres above the horizon; "
               "lobe 1 has the most energy")
                .arg(FitSettings::kEditableLambdaFloor)
          : tr("Unconstrained fit: lobes may cancel each other (negative colours) or grow away "
               "from their centres (negative bandwidths), so one lobe's edit can move the texel "
               "far; fit with \"editable lobes\" for lobes to edit one at a time"));
  QStringList shown;
  for (int j = 0; j < L.J; ++j)
    if (doc_->lobeShown(j)) shown << QString::number(j + 1);
  visibilityLabel_->setText(
      doc_->showsEveryLobe()
          ? QString()
          : tr("The views show lobe(s) %1 of %2 (the SE ratio is the whole model's)")
                .arg(shown.isEmpty() ? tr("none") : shown.join(", "))
                .arg(L.J));
  syncLobeButtons();
  const int targets = int(doc_->editTargets().size());
  targetLabel_->setText(targets > 1 ? tr("Edits apply to the %1 selected texels, as %2; the "
                                         "table shows texel (%3, %4) of them")
                                          .arg(targets)
                                          .arg(applyMode_->currentText())
                                          .arg(t % W)
                                          .arg(t / W)
                                    : tr("Edits apply to this texel"));
  if (haveSliderField_) {
    const Field f = sliderField_;
    const auto [lo, hi] = range(f);
    const double v = value(L.J, L.Np, x.data(), f);
    static const char* const kNames[] = {"mu", "theta", "phi", "lambda", "alpha"};
    sliderLabel_->setText(f.kind == Field::Alpha ? QString("alpha_%1,%2").arg(f.c + 1).arg(f.n + 1)
                          : f.kind == Field::Mu
                              ? QString("mu_%1 %2").arg(f.j + 1).arg("RGB"[f.c])
                              : QString("%1_%2,%3").arg(kNames[f.kind]).arg(f.j + 1).arg(f.n + 1));
    if (!slider_->isSliderDown())
      slider_->setValue(int(std::lround((v - lo) / (hi - lo) * kSliderSteps)));
  }
  updating_ = was;
  updateEnabled();
  emit overlayChanged();
}

}  // namespace lobe::ui

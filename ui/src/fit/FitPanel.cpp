#include "lobe/ui/fit/FitPanel.h"

#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleValidator>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QThread>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "fit/FitChartView.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/util/Error.h"

namespace lobe::ui {

namespace {
// The betas of Eq. (15) in the CLI's --smooth order (MU,XI,LAMBDA,LX,ALPHA).
const char* const kBetaNames[5] = {"betaMu", "betaXi", "betaLambda", "betaLx", "betaAlpha"};
const char* const kBetaLabels[5] = {"beta mu (16)", "beta xi (17)", "beta lambda (18)",
                                    "beta lx (19)", "beta alpha (20)"};
// What each beta smooths, for its tooltip (the equation follows).
const char* const kBetaTips[5] = {
    "How strongly neighbouring texels' lobe colours mu are pulled together (Eq. 16)",
    "How strongly neighbouring texels' lobe centres xi are pulled together (Eq. 17)",
    "How strongly neighbouring texels' lobe bandwidths lambda are pulled together (Eq. 18)",
    "How strongly the product lambda xi (a lobe's sharpness times its direction) is pulled "
    "together across neighbours (Eq. 19)",
    "How strongly neighbouring texels' parameterization alphas are pulled together (Eq. 20)"};
}  // namespace

double estimateSecondsLeft(const std::vector<double>& levelTexels, int level, double levelFraction,
                           double elapsedSeconds) {
  if (level < 0 || level >= int(levelTexels.size()) || elapsedSeconds <= 0.0) return -1.0;
  double total = 0.0, done = 0.0;
  for (int l = 0; l < int(levelTexels.size()); ++l) {
    total += levelTexels[std::size_t(l)];
    if (l < level) done += levelTexels[std::size_t(l)];
  }
  done += std::clamp(levelFraction, 0.0, 1.0) * levelTexels[std::size_t(level)];
  if (done <= 0.0 || total <= 0.0) return -1.0;
  return elapsedSeconds * (total - done) / done;
}

FitPanel::FitPanel(StudioDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document), controller_(new FitController(document, this)) {
  auto* form = new QFormLayout;
  lobes_ = new QSpinBox;
  lobes_->setObjectName("lobes");
  lobes_->setRange(1, 64);
  lobes_->setToolTip(tr("J: lobes per texel"));
  variates_ = new QSpinBox;
  variates_->setObjectName("variates");
  variates_->setRange(1, 8);
  variates_->setToolTip(tr("Np: variates per lobe (Eq. 4)"));
  param_ = new QComboBox;
  param_->setObjectName("parameterization");
  param_->addItem(tr("optimized"), "optimized");
  param_->addItem(tr("fixed"), "fixed");
  param_->setToolTip(tr("Eq. (12): alphas optimised per texel, or fixed at (1,1), (1,0), (0,1)"));
  form->addRow(tr("Lobes J"), lobes_);
  form->addRow(tr("Variates Np"), variates_);
  form->addRow(tr("Parameterization"), param_);
  for (int i = 0; i < 5; ++i) {
    beta_[i] = new QLineEdit;
    beta_[i]->setObjectName(kBetaNames[i]);
    auto* v = new QDoubleValidator(0.0, 1e12, 12, beta_[i]);
    v->setNotation(QDoubleValidator::ScientificNotation);
    v->setLocale(QLocale::c());
    beta_[i]->setValidator(v);
    beta_[i]->setToolTip(tr(kBetaTips[i]) + tr("; relative to ||rho_t||, 0 turns it off"));
    form->addRow(tr(kBetaLabels[i]), beta_[i]);
  }
  hierarchy_ = new QCheckBox(tr("hierarchical"));
  hierarchy_->setObjectName("hierarchy");
  hierarchy_->setToolTip(
      tr("Fit a pyramid coarse to fine, each level starting from the coarser "
         "one (section 5); off: every texel from its own guess"));
  form->addRow(QString(), hierarchy_);
  editable_ = new QCheckBox(tr("editable lobes"));
  editable_->setObjectName("editable");
  editable_->setToolTip(
      tr("Keep every lobe physical and readable: colours >= 0, bandwidths >= 0.1, "
         "centres above the horizon, lobes ordered by energy; costs some SE ratio "
         "(lobe fit --editable)"));
  form->addRow(QString(), editable_);
  passes_ = new QSpinBox;
  passes_->setObjectName("passes");
  passes_->setRange(1, 100);
  finestPasses_ = new QSpinBox;
  finestPasses_->setObjectName("finestPasses");
  finestPasses_->setRange(0, 100);
  finestPasses_->setSpecialValueText(tr("as the others"));
  form->addRow(tr("Passes per level"), passes_);
  form->addRow(tr("Passes, finest level"), finestPasses_);
  backend_ = new QComboBox;
  backend_->setObjectName("backend");
  backend_->addItem("cpu", "cpu");
  backend_->addItem(tr("gl (compute shaders)"), "gl");
  threads_ = new QSpinBox;
  threads_->setObjectName("threads");
  threads_->setRange(0, 1024);
  threads_->setSpecialValueText(tr("all (%1)").arg(QThread::idealThreadCount()));
  form->addRow(tr("Backend"), backend_);
  form->addRow(tr("Threads"), threads_);

  start_ = new QPushButton(tr("Start"));
  start_->setObjectName("start");
  pause_ = new QPushButton(tr("Pause"));
  pause_->setObjectName("pause");
  resume_ = new QPushButton(tr("Resume"));
  resume_->setObjectName("resume");
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->setObjectName("cancel");
  clear_ = new QPushButton(tr("Clear old runs"));
  clear_->setObjectName("clearRuns");
  // Two rows, so the panel fits a narrow dock.
  auto* buttons = new QGridLayout;
  buttons->addWidget(start_, 0, 0);
  buttons->addWidget(pause_, 0, 1);
  buttons->addWidget(resume_, 0, 2);
  buttons->addWidget(cancel_, 1, 0);
  buttons->addWidget(clear_, 1, 1, 1, 2);

  levelBar_ = new QProgressBar;
  levelBar_->setObjectName("levelProgress");
  levelBar_->setFormat(tr("level %v of %m"));
  levelBar_->setRange(0, 1);
  levelBar_->setValue(0);
  texelBar_ = new QProgressBar;
  texelBar_->setObjectName("texelProgress");
  texelBar_->setFormat(tr("texels of the level: %p%"));
  texelBar_->setRange(0, 1);
  texelBar_->setValue(0);
  stage_ = new QLabel;
  stage_->setObjectName("stage");
  timeLeft_ = new QLabel;
  timeLeft_->setObjectName("timeLeft");
  timeLeft_->setToolTip(
      tr("Estimated from the texel counts of the levels done and still to do, at the rate so "
         "far; finer levels cost more per texel, so it tends to be low early on"));
  status_ = new QLabel;
  status_->setObjectName("status");
  status_->setWordWrap(true);
  chart_ = new FitChartView;
  chart_->setObjectName("chart");

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addLayout(buttons);
  layout->addWidget(levelBar_);
  layout->addWidget(texelBar_);
  layout->addWidget(stage_);
  layout->addWidget(timeLeft_);
  layout->addWidget(chart_, 1);
  layout->addWidget(chart_->legend());
  layout->addWidget(status_);

  setRequest(FitRequest{});

  connect(start_, &QPushButton::clicked, this, &FitPanel::startClicked);
  connect(pause_, &QPushButton::clicked, controller_, &FitController::pause);
  connect(pause_, &QPushButton::clicked, this, [this] {
    status_->setText(tr("Pausing at the next step..."));
    pause_->setEnabled(false);
  });
  connect(resume_, &QPushButton::clicked, this, &FitPanel::resumeClicked);
  connect(cancel_, &QPushButton::clicked, controller_, &FitController::cancel);
  // The same as menu actions with shortcuts (the main window puts them in Fit).
  pauseAction_ = new QAction(tr("&Pause Fit"), this);
  pauseAction_->setShortcut(QKeySequence(Qt::Key_F6));
  resumeAction_ = new QAction(tr("&Resume Fit"), this);
  resumeAction_->setShortcut(QKeySequence(Qt::Key_F7));
  cancelAction_ = new QAction(tr("&Cancel Fit"), this);
  cancelAction_->setShortcut(QKeySequence(Qt::SHIFT | Qt::Key_F5));
  connect(pauseAction_, &QAction::triggered, pause_, &QPushButton::click);
  connect(resumeAction_, &QAction::triggered, resume_, &QPushButton::click);
  connect(cancelAction_, &QAction::triggered, cancel_, &QPushButton::click);
  pause_->setToolTip(tr("Stop at the next step, keeping the state (F6)"));
  resume_->setToolTip(tr("Continue a paused fit with the betas and passes shown (F7)"));
  cancel_->setToolTip(tr("Stop and discard the run; the project stays as it was (Shift+F5)"));
  start_->setToolTip(tr("Fit the open input with these settings (F5)"));
  clear_->setToolTip(tr("Remove every finished run from the chart"));
  connect(clear_, &QPushButton::clicked, this, [this] {
    chart_->clearFinished(controller_->isRunning() ? controller_->runIndex() : -1);
  });
  connect(controller_, &FitController::started, this, [this](int run, const QString& label) {
    chart_->beginRun(run, label);
    resetProgress();
    status_->setText(tr("Fitting %1").arg(label));
  });
  connect(controller_, &FitController::progress, this, &FitPanel::onProgress);
  connect(controller_, &FitController::pausedChanged, this, [this](bool paused) {
    status_->setText(paused ? tr("Paused: betas and passes may be changed before Resume")
                            : tr("Fitting"));
    updateButtons();
  });
  connect(controller_, &FitController::runningChanged, this, &FitPanel::updateButtons);
  connect(controller_, &FitController::message, status_, &QLabel::setText);
  connect(controller_, &FitController::failed, status_, &QLabel::setText);
  connect(controller_, &FitController::cancelled, this, [this] {
    resetProgress();
    status_->setText(tr("Cancelled; the project is unchanged"));
  });
  connect(controller_, &FitController::finished, this, [this](double se, double seconds) {
    levelBar_->setValue(levelBar_->maximum());
    texelBar_->setValue(texelBar_->maximum());
    timeLeft_->clear();
    status_->setText(tr("Done: SE ratio %1 % in %2 s (undo: Edit > Undo \"Fit\")")
                         .arg(se, 0, 'f', 4)
                         .arg(seconds, 0, 'f', 1));
  });
  connect(doc_, &StudioDocument::inputChanged, this, &FitPanel::updateButtons);
  connect(doc_, &StudioDocument::projectChanged, this, &FitPanel::showOpenedProject);
  connect(doc_, &StudioDocument::busyChanged, this, &FitPanel::updateButtons);
  updateButtons();
}

FitPanel::~FitPanel() = default;

HierarchySettings FitPanel::hierarchyFromWidgets() const {
  HierarchySettings h;
  h.enabled = hierarchy_->isChecked();
  for (int i = 0; i < 5; ++i) {
    bool ok = false;
    const double b = QLocale::c().toDouble(beta_[i]->text().trimmed(), &ok);
    if (!ok || !std::isfinite(b) || b < 0)
      throw InputError(std::string("fit: ") + kBetaLabels[i] + ": '" +
                       beta_[i]->text().toStdString() + "' is not a non-negative number");
    h.smoothness.beta[std::size_t(i)] = b;
  }
  h.maxPasses = passes_->value();
  h.finestPasses = finestPasses_->value();
  return h;
}

FitRequest FitPanel::request() const {
  FitRequest r;
  r.settings.lobes = lobes_->value();
  r.settings.variates = variates_->value();
  r.settings.parameterization =
      parseParameterization(param_->currentData().toString().toStdString());
  r.settings.editable = editable_->isChecked();
  r.hierarchy = hierarchyFromWidgets();
  r.backend = backend_->currentData().toString();
  r.threads = threads_->value();
  return r;
}

void FitPanel::setRequest(const FitRequest& r) {
  lobes_->setValue(r.settings.lobes);
  variates_->setValue(r.settings.variates);
  param_->setCurrentIndex(
      param_->findData(QString::fromStdString(toString(r.settings.parameterization))));
  for (int i = 0; i < 5; ++i)
    beta_[i]->setText(QLocale::c().toString(r.hierarchy.smoothness.beta[std::size_t(i)], 'g', 6));
  hierarchy_->setChecked(r.hierarchy.enabled);
  editable_->setChecked(r.settings.editable);
  passes_->setValue(r.hierarchy.maxPasses);
  finestPasses_->setValue(r.hierarchy.finestPasses);
  backend_->setCurrentIndex(std::max(0, backend_->findData(r.backend)));
  threads_->setValue(r.threads);
}

void FitPanel::startClicked() {
  FitRequest r;
  try {
    r = request();
  } catch (const std::exception& e) {
    status_->setText(QString::fromUtf8(e.what()));
    emit controller_->failed(QString::fromUtf8(e.what()));
    return;
  }
  controller_->start(r);
}

void FitPanel::resumeClicked() {
  try {
    HierarchySettings h = hierarchyFromWidgets();
    // The hierarchy switch shapes the state; it stays as the fit began.
    h.enabled = controller_->request().hierarchy.enabled;
    controller_->resumeWith(h);
  } catch (const std::exception& e) {
    status_->setText(QString::fromUtf8(e.what()));
    emit controller_->failed(QString::fromUtf8(e.what()));
  }
}

void FitPanel::onProgress(const FitProgress& p) {
  if (p.run != controller_->runIndex()) return;
  levelBar_->setRange(0, std::max(1, p.levelCount));
  levelBar_->setValue(p.level + 1);
  texelBar_->setRange(0, std::max(1, p.texelsTotal));
  texelBar_->setValue(p.texelsDone);
  stage_->setText(tr("%1 | SE %2 % | %3 s")
                      .arg(p.stage)
                      .arg(p.seRatioPercent, 0, 'f', 4)
                      .arg(p.seconds, 0, 'f', 1));
  if (controller_->isRefining()) return;
  chart_->addPoint(p.run, p.seconds, p.seRatioPercent, p.level, p.level == p.levelCount - 1);
  // The fit's levels are the pyramid's finest p.levelCount, coarsest first.
  std::vector<double> texels;
  const Pyramid& pyramid = doc_->pyramid();
  for (int l = std::max(0, pyramid.levelCount() - p.levelCount); l < pyramid.levelCount(); ++l)
    texels.push_back(double(pyramid.level(l).width()) * pyramid.level(l).height());
  const double fraction = p.texelsTotal > 0 ? double(p.texelsDone) / p.texelsTotal : 0.0;
  const double left = estimateSecondsLeft(texels, p.level, fraction, p.seconds);
  timeLeft_->setText(left < 0 ? tr("Time left: estimating\u2026")
                              : tr("Time left: about %1 s (from the level sizes)")
                                    .arg(QString::number(left, 'f', left < 10 ? 1 : 0)));
}

void FitPanel::resetProgress() {
  levelBar_->setRange(0, 1);
  levelBar_->setValue(0);
  texelBar_->setRange(0, 1);
  texelBar_->setValue(0);
  stage_->clear();
  timeLeft_->clear();
}

// A project opened from a file brings its fit's trace (the report's "trace")
// and SE ratio back into the panel.
void FitPanel::showOpenedProject() {
  if (controller_->isRunning() || !doc_->hasProject()) return;
  const QString path = doc_->projectPath();
  if (path.isEmpty() || path == tracedPath_) return;
  tracedPath_ = path;
  const Project& p = doc_->project();
  const QString label = tr("saved: J=%1 Np=%2 %3")
                            .arg(p.settings.lobes)
                            .arg(p.settings.variates)
                            .arg(QString::fromStdString(toString(p.settings.parameterization)));
  if (p.report.contains("trace")) chart_->addTrace(++savedRuns_, label, p.report["trace"]);
  if (p.report.contains("se_ratio_percent"))
    status_->setText(tr("Opened %1: SE ratio %2 %, fitted in %3 s")
                         .arg(QFileInfo(path).fileName())
                         .arg(p.report.value("se_ratio_percent", 0.0), 0, 'f', 4)
                         .arg(p.report.value("fit_seconds", 0.0), 0, 'f', 1));
}

void FitPanel::updateButtons() {
  const bool running = controller_->isRunning();
  const bool fitting = running && !controller_->isRefining();
  const bool paused = controller_->isPaused();
  start_->setEnabled(!running && doc_->hasInput() && !doc_->busy());
  pause_->setEnabled(fitting && !paused);
  resume_->setEnabled(fitting && paused);
  cancel_->setEnabled(running);
  pauseAction_->setEnabled(pause_->isEnabled());
  resumeAction_->setEnabled(resume_->isEnabled());
  cancelAction_->setEnabled(cancel_->isEnabled());
  // The model's shape is fixed for a run; the betas and passes can change while paused.
  for (QWidget* w : {static_cast<QWidget*>(lobes_), static_cast<QWidget*>(variates_),
                     static_cast<QWidget*>(param_), static_cast<QWidget*>(hierarchy_),
                     static_cast<QWidget*>(editable_), static_cast<QWidget*>(backend_),
                     static_cast<QWidget*>(threads_)})
    w->setEnabled(!running);
  for (QWidget* w : {static_cast<QWidget*>(passes_), static_cast<QWidget*>(finestPasses_)})
    w->setEnabled(!running || paused);
  for (QLineEdit* b : beta_) b->setEnabled(!running || paused);
}

}  // namespace lobe::ui

#include "lobe/ui/MainWindow.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QDir>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenuBar>
#include <QMimeData>
#include <QSettings>
#include <QSpinBox>
#include <QStandardPaths>
#include <QStatusBar>
#include <QStyleFactory>
#include <QToolBar>
#include <QUndoStack>
#include <QUrl>
#include <QVBoxLayout>

#include "export/ExportDialog.h"
#include "lobe/project/Project.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/fit/ErrorMapView.h"
#include "lobe/ui/fit/FitController.h"
#include "lobe/ui/fit/FitPanel.h"
#include "lobe/ui/views/BtfView.h"
#include "lobe/ui/views/HemisphereView.h"
#include "lobe/ui/views/LargeSurfaceView.h"
#include "lobe/ui/views/PreviewPanel.h"
#include "lobe/ui/views/PreviewView.h"
#include "lobe/ui/views/SliceView.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

// Resources of a static library are registered by hand (outside any namespace).
static void initUiResources() {
  Q_INIT_RESOURCE(lobe_ui);
}

namespace lobe::ui {
namespace {

constexpr int kMaxRecent = 10;
constexpr int kDefaultAutosaveSeconds = 120;

QString appDataDir() {
  const QString dir = QStandardPaths::writableLocation(QStandardPaths::AppDataLocation);
  QDir().mkpath(dir);
  return dir;
}

bool isProjectPath(const QString& path) {
  return path.endsWith(".lobe", Qt::CaseInsensitive);
}

}  // namespace

// Section 6.3's texture synthesis shown against tiling (docs/GUI.md, "Large surface").
void MainWindow::addLargeSurfacePanel() {
  auto* panel = new QWidget(this);
  auto* view = new LargeSurfaceView(document_, panel);
  auto* samples = new QSpinBox(panel);
  samples->setObjectName("largeSurfaceSamples");
  samples->setRange(2, 16);
  samples->setValue(view->samplesAcross());
  samples->setPrefix(tr("Surface "));
  samples->setSuffix(tr(" \u00d7 samples"));
  samples->setToolTip(tr("The surface's size in samples along each edge"));
  auto* seed = new QSpinBox(panel);
  seed->setObjectName("largeSurfaceSeed");
  seed->setRange(0, 1 << 30);
  seed->setValue(int(view->seed()));
  seed->setPrefix(tr("Seed "));
  auto* bar = new QToolBar(panel);
  bar->addWidget(samples);
  bar->addWidget(seed);
  auto* layout = new QVBoxLayout(panel);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addWidget(bar);
  layout->addWidget(view, 1);
  connect(samples, &QSpinBox::valueChanged, view, &LargeSurfaceView::setSamplesAcross);
  connect(seed, &QSpinBox::valueChanged, view, &LargeSurfaceView::setSeed);
  addPanel("largesurface", tr("Large Surface"), panel, Qt::RightDockWidgetArea);
}

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), document_(new StudioDocument(this)) {
  initUiResources();
  setObjectName("MainWindow");
  setAcceptDrops(true);
  setDockOptions(QMainWindow::AnimatedDocks | QMainWindow::AllowTabbedDocks |
                 QMainWindow::AllowNestedDocks);
  setWindowIcon(QIcon(":/icons/lobe-studio.svg"));

  btfView_ = new BtfView(document_, this);
  setCentralWidget(btfView_);
  sliceView_ = new SliceView(document_, this);
  previewPanel_ = new PreviewPanel(document_, this);

  statusInfo_ = new QLabel(this);
  statusBar()->addPermanentWidget(statusInfo_);
  connect(btfView_, &BtfView::pixelInfo, this,
          [this](const QString& s) { statusBar()->showMessage(s); });
  connect(sliceView_, &SliceView::hoverInfo, this,
          [this](const QString& s) { statusBar()->showMessage(s); });
  if (previewPanel_->view())
    connect(previewPanel_->view(), &PreviewView::statusMessage, this,
            [this](const QString& s) { statusBar()->showMessage(s, 4000); });

  buildActions();
  buildMenus();
  addPanel("slices", tr("Slices"), sliceView_, Qt::RightDockWidgetArea);
  addPanel("preview", tr("3D Preview"), previewPanel_, Qt::RightDockWidgetArea);
  addLargeSurfacePanel();
  addFitEditPanels();
  arrangeForScreen();

  connect(document_, &StudioDocument::modifiedChanged, this, &MainWindow::refreshTitle);
  connect(document_, &StudioDocument::projectChanged, this, &MainWindow::refreshTitle);
  connect(document_, &StudioDocument::inputChanged, this, &MainWindow::refreshTitle);
  connect(document_, &StudioDocument::busyChanged, this, &MainWindow::refreshTitle);
  connect(&autosave_, &QTimer::timeout, this, &MainWindow::autosaveNow);
  setAutosaveInterval(QSettings().value("autosave/seconds", kDefaultAutosaveSeconds).toInt());
  rebuildRecentMenu();
  refreshTitle();
}

// The document is a child: ~QWidget deletes it after this body has run, when this
// is no longer a MainWindow, so none of its signals may reach this any more.
MainWindow::~MainWindow() {
  document_->disconnect(this);
  // A background open stops at its next progress report (a sample being
  // generated finishes first); its result, queued to this, is dropped.
  if (openCancel_) *openCancel_ = true;
  if (openThread_.joinable()) openThread_.join();
}

void MainWindow::applyStudioStyle() {
  QApplication::setStyle(QStyleFactory::create("Fusion"));
  QPalette p;
  const QColor window(45, 45, 48), base(30, 30, 33), text(222, 222, 222), dim(128, 128, 128);
  p.setColor(QPalette::Window, window);
  p.setColor(QPalette::WindowText, text);
  p.setColor(QPalette::Base, base);
  p.setColor(QPalette::AlternateBase, QColor(38, 38, 41));
  p.setColor(QPalette::ToolTipBase, QColor(60, 60, 64));
  p.setColor(QPalette::ToolTipText, text);
  p.setColor(QPalette::PlaceholderText, dim);
  p.setColor(QPalette::Text, text);
  p.setColor(QPalette::Button, QColor(56, 56, 60));
  p.setColor(QPalette::ButtonText, text);
  p.setColor(QPalette::BrightText, QColor(255, 90, 90));
  p.setColor(QPalette::Highlight, QColor(42, 130, 218));
  p.setColor(QPalette::HighlightedText, Qt::white);
  p.setColor(QPalette::Link, QColor(90, 170, 250));
  p.setColor(QPalette::Light, QColor(70, 70, 74));
  p.setColor(QPalette::Midlight, QColor(60, 60, 64));
  p.setColor(QPalette::Mid, QColor(40, 40, 43));
  p.setColor(QPalette::Dark, QColor(25, 25, 27));
  p.setColor(QPalette::Shadow, QColor(10, 10, 10));
  for (auto role : {QPalette::WindowText, QPalette::Text, QPalette::ButtonText})
    p.setColor(QPalette::Disabled, role, dim);
  p.setColor(QPalette::Disabled, QPalette::Button, QColor(48, 48, 51));
  QApplication::setPalette(p);
}

PreviewView* MainWindow::previewView() const {
  return previewPanel_->view();
}

QDockWidget* MainWindow::panel(const QString& id) const {
  return findChild<QDockWidget*>("panel." + id, Qt::FindDirectChildrenOnly);
}

QMenu* MainWindow::menuNamed(const QString& title) {
  for (QAction* a : menuBar()->actions())
    if (a->menu() && a->text() == title) return a->menu();
  return menuBar()->addMenu(title);
}

void MainWindow::buildActions() {}

void MainWindow::buildMenus() {
  QMenu* file = menuNamed(tr("&File"));
  QAction* open = file->addAction(tr("&Open\u2026"), this, &MainWindow::openDialog);
  open->setShortcut(QKeySequence(tr("Ctrl+O")));
  open->setToolTip(tr("Open a project (.lobe) or a BTF (.btf, .lbtf)"));
  file->addAction(tr("Open Image &Folder\u2026"), this, &MainWindow::openFolderDialog)
      ->setShortcut(QKeySequence(tr("Ctrl+Shift+O")));
  QMenu* samples = file->addMenu(tr("Open &Sample"));
  for (const std::string& name : synth::materialNames()) {
    const QString spec = name == "default" ? "@default" : "@" + QString::fromStdString(name);
    samples->addAction(spec, this, [this, spec] { openPath(spec); });
  }
  recentMenu_ = file->addMenu(tr("Open &Recent"));
  file->addSeparator();
  saveAction_ = file->addAction(tr("&Save Project"), this, [this] { save(); });
  saveAction_->setShortcut(QKeySequence(tr("Ctrl+S")));
  saveAsAction_ = file->addAction(tr("Save Project &As\u2026"), this, [this] { saveAsDialog(); });
  saveAsAction_->setShortcut(QKeySequence(tr("Ctrl+Shift+S")));
  exportAction_ = nullptr;
  addExport();
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"), this, &QWidget::close);
  quit->setShortcut(QKeySequence(tr("Ctrl+Q")));
  quit->setMenuRole(QAction::QuitRole);

  QMenu* edit = menuNamed(tr("&Edit"));
  QAction* undo = document_->undoStack()->createUndoAction(this, tr("&Undo"));
  undo->setShortcut(QKeySequence(tr("Ctrl+Z")));
  QAction* redo = document_->undoStack()->createRedoAction(this, tr("&Redo"));
  redo->setShortcuts({QKeySequence(tr("Ctrl+Shift+Z")), QKeySequence(tr("Ctrl+Y"))});
  edit->addAction(undo);
  edit->addAction(redo);
  edit->addSeparator();
  edit->addAction(tr("Clear &Selection"), this, [this] { document_->setSelection({}); })
      ->setShortcut(QKeySequence(Qt::Key_Escape));

  QMenu* view = menuNamed(tr("&View"));
  const struct {
    QString text;
    DisplayMode mode;
    Qt::Key key;
  } modes[] = {{tr("&Raw"), DisplayMode::Raw, Qt::Key_1},
               {tr("&Fitted"), DisplayMode::Fitted, Qt::Key_2},
               {tr("&Difference"), DisplayMode::Difference, Qt::Key_3},
               {tr("&Error (false colour)"), DisplayMode::Error, Qt::Key_4}};
  for (const auto& m : modes) {
    const DisplayMode mode = m.mode;
    view->addAction(m.text, this, [this, mode] { document_->setDisplayMode(mode); })
        ->setShortcut(QKeySequence(m.key));
  }
  // A/B comparison as in tev: one key flips between the measured and the fit.
  QAction* flip = view->addAction(tr("Flip Raw \u2194 Fitted"), this, [this] {
    document_->setDisplayMode(document_->displayMode() == DisplayMode::Raw ? DisplayMode::Fitted
                                                                           : DisplayMode::Raw);
  });
  flip->setObjectName("flipRawFitted");
  flip->setShortcut(QKeySequence(Qt::Key_A));
  view->addAction(tr("Exposure &Up"), this,
                  [this] { document_->setExposure(document_->exposure() + 0.5); })
      ->setShortcut(QKeySequence(Qt::Key_Plus));
  view->addAction(tr("Exposure Do&wn"), this,
                  [this] { document_->setExposure(document_->exposure() - 0.5); })
      ->setShortcut(QKeySequence(Qt::Key_Minus));
  view->addAction(tr("Fit Texture to &Window"), btfView_, &BtfView::fitToWindow)
      ->setShortcut(QKeySequence(Qt::Key_F));
  view->addSeparator();
  panelsMenu_ = view->addMenu(tr("&Panels"));
  view->addAction(tr("Reset &Layout"), this, &MainWindow::resetLayout);

  menuNamed(tr("F&it"));  // filled by the fit panel, kept before Help
  QMenu* help = menuNamed(tr("&Help"));
  help->addAction(tr("&Keyboard Shortcuts"), this, &MainWindow::showShortcuts)
      ->setShortcut(QKeySequence(QKeySequence::HelpContents));
  help->addAction(tr("&About Lobe Studio"), this, &MainWindow::about)
      ->setMenuRole(QAction::AboutRole);
  help->addAction(tr("About &Qt"), qApp, &QApplication::aboutQt);
}

void MainWindow::addFitEditPanels() {
  auto* fitPanel = new FitPanel(document_, this);
  addPanel("fit", tr("Fit"), fitPanel, Qt::LeftDockWidgetArea);
  QMenu* fitMenu = menuNamed(tr("F&it"));
  fitAction_ = fitMenu->addAction(tr("&Start Fit"), this, [this, fitPanel] {
    try {
      fitPanel->controller()->start(fitPanel->request());
    } catch (const std::exception& e) {
      showError(tr("Cannot start the fit"), QString::fromUtf8(e.what()));
    }
  });
  fitAction_->setShortcut(QKeySequence(Qt::Key_F5));
  for (QAction* a : {fitPanel->pauseAction(), fitPanel->resumeAction(), fitPanel->cancelAction()})
    fitMenu->addAction(a);
  auto* errorMap = new ErrorMapView(document_, this);
  errorMap->setController(fitPanel->controller());
  addPanel("errormap", tr("Error Map"), errorMap, Qt::LeftDockWidgetArea);
  auto* editor = new LobeEditor(document_, this);
  editor->setFitController(fitPanel->controller());
  // The centres on the fitted discs, where moving them shows at once.
  for (HemisphereRole role : {HemisphereRole::Light, HemisphereRole::View})
    editor->installOverlay(sliceView_->hemisphere(role, HemisphereView::Content::Fitted));
  connect(editor, &LobeEditor::failed, this,
          [this](const QString& message) { showError(tr("Lobe editor"), message); });
  addPanel("lobes", tr("Lobe Editor"), editor, Qt::LeftDockWidgetArea);
}

void MainWindow::addExport() {
  exportAction_ = menuNamed(tr("&File"))->addAction(tr("&Export\u2026"), this, [this] {
    if (!document_->hasProject()) {
      showError(tr("Nothing to export"),
                tr("There is no fitted project yet: run a fit (F5) first."));
      return;
    }
    auto* dialog = new ExportDialog(document_->project(), this);
    dialog->setAttribute(Qt::WA_DeleteOnClose);
    dialog->open();
  });
  exportAction_->setShortcut(QKeySequence(tr("Ctrl+E")));
}

// ---- Opening and saving ------------------------------------------------------

bool MainWindow::openPath(const QString& path) {
  if (path.isEmpty()) return false;
  try {
    if (document_->busy())
      throw InputError(path.toStdString() +
                       ": a fit is running; cancel it before opening another file");
    if (isProjectPath(path)) {
      if (!maybeSave()) return false;
      document_->openProject(path);
    } else {
      if (document_->hasProject() && !maybeSave()) return false;
      document_->openInput(path);
    }
    if (document_->pickedTexel() < 0 && document_->width() > 0)
      document_->setPickedTexel((document_->height() / 2) * document_->width() +
                                document_->width() / 2);
    addRecent(path);
    statusBar()->showMessage(tr("Opened %1").arg(path), 5000);
    return true;
  } catch (const std::exception& e) {
    // Core's messages name the file already ("<path>: <problem>"); say so if not.
    QString message = QString::fromUtf8(e.what());
    if (!message.contains(path)) message = path + ": " + message;
    showError(tr("Cannot open %1")
                  .arg(QFileInfo(path).fileName().isEmpty() ? path : QFileInfo(path).fileName()),
              message);
    return false;
  }
}

bool MainWindow::save() {
  if (!document_->hasProject()) {
    showError(tr("Nothing to save"), tr("There is no fitted project yet: run a fit (F5) first."));
    return false;
  }
  if (document_->projectPath().isEmpty() || document_->projectPath() == autosavePath())
    return saveAsDialog();
  return saveAs(document_->projectPath());
}

bool MainWindow::saveAs(const QString& path) {
  try {
    if (!document_->hasProject())
      throw InputError(path.toStdString() + ": there is no fitted project to save");
    document_->saveProject(path);
    addRecent(path);
    QFile::remove(autosavePath());
    statusBar()->showMessage(tr("Saved %1").arg(path), 5000);
    refreshTitle();
    return true;
  } catch (const std::exception& e) {
    QString message = QString::fromUtf8(e.what());
    if (!message.contains(path)) message = path + ": " + message;
    showError(tr("Cannot save %1").arg(QFileInfo(path).fileName()), message);
    return false;
  }
}

bool MainWindow::saveAsDialog() {
  if (!document_->hasProject()) return save();
  QString start = document_->projectPath();
  if (start.isEmpty() || start == autosavePath())
    start = QDir(QSettings().value("files/lastDir", QDir::homePath()).toString())
                .filePath(
                    QString(document_->inputSpec()).remove('@').replace(':', '-').section('/', -1) +
                    ".lobe");
  QString path =
      QFileDialog::getSaveFileName(this, tr("Save Project"), start, tr("Lobe projects (*.lobe)"));
  if (path.isEmpty()) return false;
  QSettings().setValue("files/lastDir", QFileInfo(path).absolutePath());
  if (!isProjectPath(path)) path += ".lobe";
  return saveAs(path);
}

void MainWindow::openDialog() {
  const QString dir = QSettings().value("files/lastDir", QDir::homePath()).toString();
  const QString path = QFileDialog::getOpenFileName(
      this, tr("Open"), dir,
      tr("Projects and BTFs (*.lobe *.btf *.lbtf);;Lobe projects (*.lobe);;Bonn BTF (*.btf);;"
         "Lobe BTF store (*.lbtf);;All files (*)"));
  if (path.isEmpty()) return;
  QSettings().setValue("files/lastDir", QFileInfo(path).absolutePath());
  openPath(path);
}

void MainWindow::openFolderDialog() {
  const QString dir = QSettings().value("files/lastDir", QDir::homePath()).toString();
  const QString path =
      QFileDialog::getExistingDirectory(this, tr("Open Image Folder (UBO2003, UTIA, ATRIUM)"), dir);
  if (path.isEmpty()) return;
  QSettings().setValue("files/lastDir", path);
  openPath(path);
}

void MainWindow::showError(const QString& title, const QString& message) {
  lastError_ = message;
  log::error((title + ": " + message).toStdString());
  auto* box = new QMessageBox(QMessageBox::Critical, title, message, QMessageBox::Ok, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->setObjectName("errorDialog");
  box->open();
}

QStringList MainWindow::recentFiles() const {
  return QSettings().value("files/recent").toStringList();
}

void MainWindow::addRecent(const QString& path) {
  // Inputs like @default are kept as given; files by their absolute path.
  const QString key = path.startsWith('@') ? path : QFileInfo(path).absoluteFilePath();
  QStringList list = recentFiles();
  list.removeAll(key);
  list.prepend(key);
  while (list.size() > kMaxRecent) list.removeLast();
  QSettings().setValue("files/recent", list);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  recentMenu_->clear();
  const QStringList list = recentFiles();
  for (int i = 0; i < list.size(); ++i) {
    const QString path = list[i];
    QAction* a = recentMenu_->addAction(QString("&%1  %2").arg((i + 1) % 10).arg(path), this,
                                        [this, path] { openPath(path); });
    a->setToolTip(path);
  }
  if (list.isEmpty()) recentMenu_->addAction(tr("(none)"))->setEnabled(false);
  recentMenu_->addSeparator();
  recentMenu_->addAction(tr("Clear List"), this, [this] {
    QSettings().remove("files/recent");
    rebuildRecentMenu();
  });
}

void MainWindow::refreshTitle() {
  QString name = tr("untitled");
  if (!document_->projectPath().isEmpty() && document_->projectPath() != autosavePath())
    name = QFileInfo(document_->projectPath()).fileName();
  else if (document_->hasInput())
    name = document_->inputSpec().section('/', -1) +
           (document_->hasProject() ? tr(" (unsaved fit)") : "");
  setWindowTitle(QString("%1[*] \u2014 Lobe Studio").arg(name));
  setWindowModified(document_->isModified());
  if (saveAction_) saveAction_->setEnabled(document_->hasProject());
  if (saveAsAction_) saveAsAction_->setEnabled(document_->hasProject());
  if (exportAction_) exportAction_->setEnabled(document_->hasProject() && !document_->busy());
  QString info;
  if (document_->hasInput())
    info = tr("%1  %2\u00d7%3 texels, %4 lights \u00d7 %5 views")
               .arg(document_->inputSpec().section('/', -1))
               .arg(document_->width())
               .arg(document_->height())
               .arg(document_->sampling().lightCount())
               .arg(document_->sampling().viewCount());
  if (document_->hasProject())
    info += tr("   J=%1 Np=%2").arg(document_->layout().J).arg(document_->layout().Np);
  if (document_->busy()) info += tr("   fitting\u2026");
  statusInfo_->setText(info);
}

bool MainWindow::maybeSave() {
  if (!document_->hasProject() || !document_->isModified()) return true;
  QMessageBox::StandardButton answer;
  if (savePrompt_) {
    answer = savePrompt_();
  } else {
    answer = QMessageBox::question(
        this, tr("Unsaved changes"), tr("The project has unsaved changes. Save them?"),
        QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
  }
  if (answer == QMessageBox::Cancel) return false;
  if (answer == QMessageBox::Save) return save();
  return true;
}

void MainWindow::closeEvent(QCloseEvent* e) {
  if (document_->busy()) {
    const auto answer =
        savePrompt_ ? QMessageBox::Cancel
                    : QMessageBox::question(this, tr("A fit is running"),
                                            tr("A fit is running. Quit anyway? The fit is lost."),
                                            QMessageBox::Yes | QMessageBox::Cancel);
    if (answer != QMessageBox::Yes) {
      e->ignore();
      return;
    }
  }
  if (!maybeSave()) {
    e->ignore();
    return;
  }
  saveLayout();
  // A clean exit: the autosave is no longer needed and the marker says so.
  QFile::remove(autosavePath());
  QFile marker(cleanExitMarkerPath());
  if (marker.open(QIODevice::WriteOnly)) marker.write("clean exit\n");
  e->accept();
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls() && !e->mimeData()->urls().isEmpty() &&
      e->mimeData()->urls().first().isLocalFile())
    e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
  const QList<QUrl> urls = e->mimeData()->urls();
  if (urls.isEmpty()) return;
  e->acceptProposedAction();
  openPath(urls.first().toLocalFile());
}

// ---- Autosave ------------------------------------------------------------------

QString MainWindow::autosavePath() {
  return QDir(appDataDir()).filePath("autosave.lobe");
}

QString MainWindow::cleanExitMarkerPath() {
  return QDir(appDataDir()).filePath("clean-exit");
}

void MainWindow::markSessionStarted() {
  QFile::remove(cleanExitMarkerPath());
}

void MainWindow::setAutosaveInterval(int seconds) {
  autosaveSeconds_ = std::max(0, seconds);
  autosave_.stop();
  if (autosaveSeconds_ > 0) autosave_.start(autosaveSeconds_ * 1000);
}

bool MainWindow::autosaveNow() {
  if (!document_->hasProject() || !document_->isModified()) return false;
  try {
    // lobe::saveProject writes a temporary file and renames it: atomic. The
    // document keeps its own path and modified flag.
    lobe::saveProject(autosavePath().toStdString(), document_->project());
    statusBar()->showMessage(tr("Autosaved to %1").arg(autosavePath()), 3000);
    return true;
  } catch (const std::exception& e) {
    statusBar()->showMessage(tr("Autosave failed: %1").arg(QString::fromUtf8(e.what())), 8000);
    log::warning(std::string("autosave: ") + e.what());
    return false;
  }
}

bool MainWindow::offerRecovery() {
  const QString autosave = autosavePath();
  if (!QFile::exists(autosave) || QFile::exists(cleanExitMarkerPath())) return false;
  bool yes;
  if (recoveryPrompt_) {
    yes = recoveryPrompt_(autosave);
  } else {
    yes = QMessageBox::question(
              this, tr("Recover unsaved work?"),
              tr("Lobe Studio did not exit cleanly last time. An autosaved project "
                 "was found:\n%1\n\nOpen it?")
                  .arg(autosave),
              QMessageBox::Open | QMessageBox::Discard, QMessageBox::Open) == QMessageBox::Open;
  }
  if (!yes) {
    QFile::remove(autosave);
    return false;
  }
  if (!openPath(autosave)) return false;
  // Recovered work is unsaved until the user saves it somewhere of their own.
  document_->setModified(true);
  refreshTitle();
  return true;
}

}  // namespace lobe::ui

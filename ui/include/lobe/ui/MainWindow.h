#pragma once
// lobe-studio's main window: the BTF view in the centre, the slice
// views, the 3D preview and the panels (fit, error map, lobe
// editor) as docks whose layout is kept in QSettings; the File menu (open a
// project or any INPUT the CLI takes, recent files, save, save as, export),
// drag and drop, shortcuts, the About box; error dialogs that name the file and
// the problem; the question on quit with unsaved changes; autosave and crash
// recovery.

#include <QMainWindow>
#include <QMessageBox>
#include <QStringList>
#include <QTimer>
#include <atomic>
#include <functional>
#include <memory>
#include <thread>

class QAction;
class QDockWidget;
class QLabel;
class QMenu;
class QProgressBar;

namespace lobe::ui {

class BtfView;
class PreviewPanel;
class PreviewView;
class SliceView;
class StudioDocument;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // The Fusion style with a dark palette (images are judged on a dark
  // surround, as in tev or BRDF Explorer). Call once after QApplication.
  static void applyStudioStyle();

  StudioDocument* document() const { return document_; }
  BtfView* btfView() const { return btfView_; }
  SliceView* sliceView() const { return sliceView_; }
  PreviewView* previewView() const;

  // Docks `widget` (the window takes ownership) under a stable object name
  // `id` (what the saved layout refers to), with a toggle in View > Panels.
  QDockWidget* addPanel(const QString& id, const QString& title, QWidget* widget,
                        Qt::DockWidgetArea area);
  QDockWidget* panel(const QString& id) const;
  // The widget a panel shows (each dock holds it in a scroll area).
  QWidget* panelContent(const QString& id) const;
  // Adds an action to a top-level menu ("&File", "&Edit", "&Fit", "&View", "&Help").
  QMenu* menuNamed(const QString& title);

  // Opens a project (.lobe) or any INPUT the CLI takes (@default,
  // @MATERIAL[:SIZE], an image folder, .btf, .lbtf). On failure shows a dialog
  // naming the path and the problem and returns false; nothing throws.
  bool openPath(const QString& path);
  // openPath without blocking the window: the project file and the input
  // (generating a sample, building its store and pyramid) are read on a worker
  // thread while the status bar shows the progress; openFinished follows on
  // the GUI thread. What lobe-studio PATH uses at start.
  void openPathInBackground(const QString& path);
  bool isOpening() const { return opening_; }
  // Save (asks for a path when the project has none) and Save As; false when
  // cancelled or failed (a dialog then says why).
  bool save();
  bool saveAs(const QString& path);

  // The error dialog: "<title>" over "<path>: <problem>". Non-blocking
  // (window-modal); the last message is kept for tests.
  void showError(const QString& title, const QString& message);
  QString lastError() const { return lastError_; }

  QStringList recentFiles() const;

  // ---- Autosave and recovery ----------------------------------------------
  // Every `seconds` (0: off) a modified project is saved to autosavePath().
  void setAutosaveInterval(int seconds);
  int autosaveInterval() const { return autosaveSeconds_; }
  static QString autosavePath();
  // The clean-exit marker: written on a normal close, removed at start.
  static QString cleanExitMarkerPath();
  bool autosaveNow();
  // At start: if an autosave is there but the last session did not exit
  // cleanly, asks (recoveryPrompt) and reopens it. True if it recovered.
  bool offerRecovery();
  // Marks this session as running (removes the clean-exit marker).
  static void markSessionStarted();

  // Hooks for tests and embedders: the quit question and the recovery
  // question. The defaults show message boxes.
  using SavePrompt = std::function<QMessageBox::StandardButton()>;
  using RecoveryPrompt = std::function<bool(const QString& autosave)>;
  void setSavePrompt(SavePrompt prompt) { savePrompt_ = std::move(prompt); }
  void setRecoveryPrompt(RecoveryPrompt prompt) { recoveryPrompt_ = std::move(prompt); }

  // The dock layout and window geometry in QSettings ("layout/state", "layout/geometry").
  void saveLayout();
  bool restoreLayout();
  // The default arrangement for the screen the window is on (View > Reset
  // Layout): the window at 94 % of the available area (at most 1680 x 1050),
  // centred; on a wide screen two dock columns with the fit panel over the error
  // map and the slices over the preview, on a medium one two columns of tabs, on
  // a narrow one a single column of tabs.
  void resetLayout();
  enum class ScreenClass { Wide, Medium, Narrow };
  static ScreenClass screenClass(const QSize& available);
  ScreenClass currentScreenClass() const { return screenClass_; }

 protected:
  void closeEvent(QCloseEvent* e) override;
 signals:
  void openFinished(bool ok);

 protected:
  void showEvent(QShowEvent* e) override;
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;

 private:
  void addLargeSurfacePanel();
  void buildActions();
  void buildMenus();
  void addFitEditPanels();
  void addExport();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  void refreshTitle();
  bool maybeSave();  // false: the user cancelled
  void openDialog();
  void openFolderDialog();
  bool saveAsDialog();
  void about();
  void showShortcuts();
  void arrangeForScreen();
  void arrangeDocks();

  StudioDocument* document_;
  BtfView* btfView_ = nullptr;
  SliceView* sliceView_ = nullptr;
  PreviewPanel* previewPanel_ = nullptr;
  QMenu* recentMenu_ = nullptr;
  QMenu* panelsMenu_ = nullptr;
  QLabel* statusInfo_ = nullptr;
  QAction* saveAction_ = nullptr;
  QAction* saveAsAction_ = nullptr;
  QAction* exportAction_ = nullptr;
  QAction* fitAction_ = nullptr;
  QString lastError_;
  QTimer autosave_;
  int autosaveSeconds_ = 0;
  ScreenClass screenClass_ = ScreenClass::Wide;
  bool shown_ = false, layoutRestored_ = false;
  // The background open (MainWindowOpen.cpp).
  struct BackgroundOpen;
  void finishBackgroundOpen(const QString& path, const std::shared_ptr<BackgroundOpen>& result);
  bool opening_ = false;
  QProgressBar* openProgress_ = nullptr;
  std::shared_ptr<std::atomic<bool>> openCancel_;
  std::thread openThread_;
  SavePrompt savePrompt_;
  RecoveryPrompt recoveryPrompt_;
};

}  // namespace lobe::ui

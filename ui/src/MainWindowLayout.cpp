// The part of MainWindow that places things: the docks (each in a scroll area,
// so a panel never sets the window's minimum size), the default arrangement
// chosen from the screen's available size, the layout kept in QSettings, and
// the Help pages.

#include <QApplication>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDockWidget>
#include <QHeaderView>
#include <QLabel>
#include <QMenuBar>
#include <QScreen>
#include <QScrollArea>
#include <QSettings>
#include <QShowEvent>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>

#include "lobe/ui/MainWindow.h"

namespace lobe::ui {

namespace {

// The panels in the order of the narrow layout's tabs.
const char* const kPanelOrder[] = {"slices", "preview", "fit", "lobes", "errormap", "largesurface"};

// Below these sizes (logical pixels, the available area of the screen) the
// default layout puts fewer docks side by side. 1600 x 900 holds two columns
// with the fit panel and error map stacked, 1100 two columns of tabs; anything
// smaller (1366 x 768 at 1.5x, 1080p at 2x) one column of tabs beside the view.
constexpr int kWideWidth = 1600, kWideHeight = 900, kMediumWidth = 1100;
// The largest default window (what the screenshots use).
constexpr int kMaxWidth = 1680, kMaxHeight = 1050;

}  // namespace

QDockWidget* MainWindow::addPanel(const QString& id, const QString& title, QWidget* widget,
                                  Qt::DockWidgetArea area) {
  auto* dock = new QDockWidget(title, this);
  dock->setObjectName("panel." + id);
  // A panel taller or wider than its dock scrolls instead of growing the window.
  auto* scroll = new QScrollArea(dock);
  scroll->setObjectName("panelScroll." + id);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setWidget(widget);
  dock->setWidget(scroll);
  dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                    QDockWidget::DockWidgetClosable);
  addDockWidget(area, dock);
  if (panelsMenu_) panelsMenu_->addAction(dock->toggleViewAction());
  return dock;
}

QWidget* MainWindow::panelContent(const QString& id) const {
  QDockWidget* dock = panel(id);
  if (!dock) return nullptr;
  auto* scroll = qobject_cast<QScrollArea*>(dock->widget());
  return scroll ? scroll->widget() : dock->widget();
}

MainWindow::ScreenClass MainWindow::screenClass(const QSize& available) {
  if (available.width() >= kWideWidth && available.height() >= kWideHeight)
    return ScreenClass::Wide;
  if (available.width() >= kMediumWidth) return ScreenClass::Medium;
  return ScreenClass::Narrow;
}

void MainWindow::arrangeForScreen() {
  const QScreen* s = screen() ? screen() : QGuiApplication::primaryScreen();
  const QRect avail = s ? s->availableGeometry() : QRect(0, 0, 1280, 800);
  // 94 % of the available area leaves room for a window manager's frame.
  const QSize size(std::min(kMaxWidth, avail.width() * 94 / 100),
                   std::min(kMaxHeight, avail.height() * 94 / 100));
  resize(size);
  move(avail.center() - QPoint(size.width() / 2, size.height() / 2));
  screenClass_ = screenClass(avail.size());
  arrangeDocks();
}

void MainWindow::arrangeDocks() {
  QList<QDockWidget*> docks;
  for (const char* id : kPanelOrder)
    if (QDockWidget* d = panel(id)) docks.push_back(d);
  if (docks.size() != int(std::size(kPanelOrder))) return;
  for (QDockWidget* d : docks) {
    d->setFloating(false);
    removeDockWidget(d);
  }
  QDockWidget *slices = docks[0], *preview = docks[1], *fit = docks[2], *lobes = docks[3],
              *errors = docks[4], *large = docks[5];
  const int w = width(), h = height();
  switch (screenClass_) {
    case ScreenClass::Wide:
      // Left: fit | lobe editor over the error map; right: slices over the preview.
      addDockWidget(Qt::LeftDockWidgetArea, fit);
      tabifyDockWidget(fit, lobes);
      addDockWidget(Qt::LeftDockWidgetArea, errors);
      splitDockWidget(fit, errors, Qt::Vertical);
      addDockWidget(Qt::RightDockWidgetArea, slices);
      addDockWidget(Qt::RightDockWidgetArea, preview);
      splitDockWidget(slices, preview, Qt::Vertical);
      tabifyDockWidget(preview, large);
      resizeDocks({fit, slices}, {w * 22 / 100, w * 32 / 100}, Qt::Horizontal);
      resizeDocks({fit, errors}, {h * 62 / 100, h * 30 / 100}, Qt::Vertical);
      resizeDocks({slices, preview}, {h * 55 / 100, h * 40 / 100}, Qt::Vertical);
      break;
    case ScreenClass::Medium:
      addDockWidget(Qt::LeftDockWidgetArea, fit);
      tabifyDockWidget(fit, lobes);
      tabifyDockWidget(lobes, errors);
      addDockWidget(Qt::RightDockWidgetArea, slices);
      tabifyDockWidget(slices, preview);
      tabifyDockWidget(preview, large);
      resizeDocks({fit, slices}, {w * 27 / 100, w * 36 / 100}, Qt::Horizontal);
      break;
    case ScreenClass::Narrow:
      addDockWidget(Qt::RightDockWidgetArea, slices);
      for (QDockWidget* d : {preview, fit, lobes, errors, large}) tabifyDockWidget(slices, d);
      resizeDocks({slices}, {w * 50 / 100}, Qt::Horizontal);
      break;
  }
  for (QDockWidget* d : docks) d->show();
  preview->raise();
  fit->raise();
  slices->raise();
}

void MainWindow::showEvent(QShowEvent* e) {
  QMainWindow::showEvent(e);
  // resizeDocks needs the final window size: the first show sets the widths again.
  if (!shown_ && !layoutRestored_) arrangeDocks();
  shown_ = true;
}

void MainWindow::saveLayout() {
  QSettings s;
  s.setValue("layout/geometry", saveGeometry());
  s.setValue("layout/state", saveState());
}

bool MainWindow::restoreLayout() {
  QSettings s;
  const bool g = restoreGeometry(s.value("layout/geometry").toByteArray());
  const bool st = restoreState(s.value("layout/state").toByteArray());
  layoutRestored_ = g && st;
  return layoutRestored_;
}

void MainWindow::resetLayout() {
  arrangeForScreen();
}

void MainWindow::showShortcuts() {
  // Built from the menus' own actions, so the page cannot disagree with them.
  struct Row {
    QString key, action, menu;
  };
  QList<Row> rows;
  std::function<void(QMenu*, const QString&)> collect = [&](QMenu* menu, const QString& path) {
    for (QAction* a : menu->actions()) {
      if (a->menu()) {
        collect(a->menu(), path + " \u25b8 " + QString(a->text()).remove('&'));
        continue;
      }
      for (const QKeySequence& k : a->shortcuts())
        rows.push_back(
            {k.toString(QKeySequence::NativeText), QString(a->text()).remove('&'), path});
    }
  };
  for (QAction* top : menuBar()->actions())
    if (top->menu()) collect(top->menu(), QString(top->text()).remove('&'));
  const QString mouse = tr("Mouse");
  rows.push_back({tr("Click"), tr("Pick a texel (BTF view) or a direction (discs)"), mouse});
  rows.push_back({tr("Drag"), tr("Select a rectangle of texels (BTF view)"), mouse});
  rows.push_back({tr("Wheel"), tr("Zoom (BTF view); a lobe's bandwidth (over its centre)"), mouse});
  rows.push_back({tr("Middle or right drag"), tr("Pan (BTF view)"), mouse});
  rows.push_back({tr("Shift / Ctrl + drag"), tr("Move light 1 / light 2 (3D preview)"), mouse});

  auto* dialog = new QDialog(this);
  dialog->setObjectName("shortcutsDialog");
  dialog->setWindowTitle(tr("Keyboard Shortcuts"));
  dialog->setAttribute(Qt::WA_DeleteOnClose);
  auto* table = new QTableWidget(int(rows.size()), 3, dialog);
  table->setObjectName("shortcutsTable");
  table->setHorizontalHeaderLabels({tr("Key"), tr("Action"), tr("Menu")});
  table->verticalHeader()->hide();
  table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  for (int i = 0; i < rows.size(); ++i) {
    table->setItem(i, 0, new QTableWidgetItem(rows[i].key));
    table->setItem(i, 1, new QTableWidgetItem(rows[i].action));
    table->setItem(i, 2, new QTableWidgetItem(rows[i].menu));
  }
  table->resizeColumnsToContents();
  table->horizontalHeader()->setStretchLastSection(true);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, dialog);
  connect(buttons, &QDialogButtonBox::rejected, dialog, &QDialog::close);
  auto* layout = new QVBoxLayout(dialog);
  layout->addWidget(table);
  layout->addWidget(buttons);
  dialog->resize(std::min(720, width()), std::min(560, height()));
  dialog->open();
}

void MainWindow::about() {
  QMessageBox box(this);
  box.setWindowTitle(tr("About Lobe Studio"));
  box.setIconPixmap(QIcon(":/icons/lobe-studio.svg").pixmap(64, 64));
  box.setText(tr("<h3>Lobe Studio</h3>"
                 "<p>Fits measured BTFs with sums of products of spherical Gaussians "
                 "(Tsai, Fang, Lin, Shih: <i>Modeling bidirectional texture functions with "
                 "multivariate spherical radial basis functions</i>, 2011), shows raw against "
                 "fitted against difference for any texel, light and view, and exports "
                 "parameter textures for engines.</p>"
                 "<p>Batch work: the <tt>lobe</tt> command line. Help \u25b8 Keyboard "
                 "Shortcuts (F1) lists every key. Qt %1.</p>")
                  .arg(QString::fromLatin1(qVersion())));
  box.exec();
}

}  // namespace lobe::ui

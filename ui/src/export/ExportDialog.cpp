// export/ExportModel.h has a member named `slots`, Qt's keyword macro: it is
// included before any Qt header defines it.
#include "lobe/export/Exporter.h"
#include "lobe/gpu/ExportShaderSource.h"
#include "lobe/util/Error.h"
// clang-format off
#include "export/ExportDialog.h"
// clang-format on

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QToolButton>
#include <QVBoxLayout>

namespace lobe::ui {
namespace {

QString percent(const nlohmann::json& v) {
  return v.is_number() ? QString("%1 %").arg(v.get<double>(), 0, 'f', 3)
                       : QStringLiteral("(not measured)");
}

QString describe(const exports::ExportReport& report) {
  const nlohmann::json& r = report.json;
  QString s = QString::fromStdString(exports::summary(report));
  s += QObject::tr("\nTexture bytes: %1 \u2192 %2\n")
           .arg(QLocale().formattedDataSize(qint64(r.value("bytes_before", std::size_t(0)))))
           .arg(QLocale().formattedDataSize(qint64(r.value("bytes_after", std::size_t(0)))));
  s += QObject::tr("SE ratio against the input: %1 (full) \u2192 %2 (exported)\n")
           .arg(percent(r.value("se_ratio_percent_before", nlohmann::json())))
           .arg(percent(r.value("se_ratio_percent_after", nlohmann::json())));
  for (const std::string& w : report.warnings)
    s += QObject::tr("warning: %1\n").arg(QString::fromStdString(w));
  s += QObject::tr("\n%1 files:\n").arg(report.files.size());
  for (const std::string& f : report.files) s += "  " + QString::fromStdString(f) + "\n";
  return s;
}

}  // namespace

ExportDialog::ExportDialog(const Project& project, QWidget* parent)
    : QDialog(parent), project_(project) {
  setWindowTitle(tr("Export Parameter Textures"));
  setObjectName("exportDialog");
  preset_ = new QComboBox(this);
  preset_->setObjectName("exportPreset");
  for (const char* p : {"exr", "gltf", "unity", "unreal", "godot"}) preset_->addItem(p);
  preset_->setToolTip(
      tr("exr: texture arrays + manifest + GLSL/HLSL; gltf: a glTF scene; "
         "unity / unreal / godot: the engine's layout, README and shader"));
  scene_ = new QLineEdit(this);
  scene_->setObjectName("exportScene");
  scene_->setPlaceholderText(tr("none: the full export"));
  scene_->setToolTip(
      tr("A scene profile (JSON, docs/EXPORT.md) leaves out what the scene does not need"));
  auto* browseScene = new QToolButton(this);
  browseScene->setText(tr("\u2026"));
  output_ = new QLineEdit(
      QSettings().value("export/lastDir", QDir::home().filePath("lobe-export")).toString(), this);
  output_->setObjectName("exportOutput");
  auto* browseOut = new QToolButton(this);
  browseOut->setText(tr("\u2026"));
  againstInput_ = new QCheckBox(
      tr("Measure SE ratios against the input (%1)").arg(QString::fromStdString(project.input)),
      this);
  againstInput_->setChecked(true);
  log_ = new QPlainTextEdit(this);
  log_->setObjectName("exportLog");
  log_->setReadOnly(true);
  log_->setMinimumSize(560, 220);
  log_->setFont(QFont("monospace"));
  busy_ = new QProgressBar(this);
  busy_->setRange(0, 0);
  busy_->setVisible(false);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, this);
  export_ = buttons->addButton(tr("Export"), QDialogButtonBox::ActionRole);
  export_->setObjectName("exportButton");

  auto* sceneRow = new QHBoxLayout;
  sceneRow->addWidget(scene_, 1);
  sceneRow->addWidget(browseScene);
  auto* outRow = new QHBoxLayout;
  outRow->addWidget(output_, 1);
  outRow->addWidget(browseOut);
  auto* form = new QFormLayout;
  form->addRow(tr("Preset"), preset_);
  form->addRow(tr("Scene profile"), sceneRow);
  form->addRow(tr("Output folder"), outRow);
  form->addRow(QString(), againstInput_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(log_, 1);
  layout->addWidget(busy_);
  layout->addWidget(buttons);

  connect(browseScene, &QToolButton::clicked, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, tr("Scene Profile"), scene_->text(),
                                                   tr("JSON (*.json)"));
    if (!f.isEmpty()) scene_->setText(f);
  });
  connect(browseOut, &QToolButton::clicked, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Output Folder"), output_->text());
    if (!d.isEmpty()) output_->setText(d);
  });
  connect(export_, &QPushButton::clicked, this, [this] { start(); });
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
}

ExportDialog::~ExportDialog() {
  if (worker_) worker_->wait();  // the worker owns copies only; let it end
}

void ExportDialog::setPreset(const QString& name) {
  preset_->setCurrentText(name);
}
void ExportDialog::setSceneProfile(const QString& path) {
  scene_->setText(path);
}
void ExportDialog::setOutputDir(const QString& path) {
  output_->setText(path);
}

bool ExportDialog::start() {
  if (worker_) return false;
  report_ = nlohmann::json();
  error_.clear();
  exports::ExportOptions options;
  const QString out = output_->text().trimmed();
  const QString scene = scene_->text().trimmed();
  try {
    options.preset = exports::parsePreset(preset_->currentText().toStdString());
    if (out.isEmpty()) throw InputError("export: choose an output folder");
    options.outputDir = out.toStdString();
    options.input = againstInput_->isChecked() ? "" : "none";
    options.shaderSource = [](std::string_view p) { return gpu::embeddedShaderSource(p); };
    if (!scene.isEmpty()) options.scene = exports::parseSceneProfile(scene.toStdString());
  } catch (const std::exception& e) {
    done(false, {}, {}, QString::fromUtf8(e.what()));
    return false;
  }
  QSettings().setValue("export/lastDir", out);
  log_->setPlainText(tr("Exporting %1 to %2\u2026").arg(preset_->currentText(), out));
  busy_->setVisible(true);
  export_->setEnabled(false);
  worker_ = QThread::create([this, options, project = project_] {
    bool ok = false;
    QString text, error;
    nlohmann::json json;
    try {
      const exports::ExportReport report = exports::exportProject(project, options);
      json = report.json;
      text = describe(report);
      ok = true;
    } catch (const std::exception& e) {
      error = QString::fromUtf8(e.what());
    }
    QMetaObject::invokeMethod(
        this, [this, ok, text, json, error] { done(ok, text, json, error); }, Qt::QueuedConnection);
  });
  connect(worker_, &QThread::finished, worker_, &QObject::deleteLater);
  worker_->start();
  return true;
}

void ExportDialog::done(bool ok, const QString& text, const nlohmann::json& report,
                        const QString& error) {
  worker_ = nullptr;
  busy_->setVisible(false);
  export_->setEnabled(true);
  report_ = report;
  error_ = error;
  log_->setPlainText(ok ? text : tr("Export failed: %1").arg(error));
  emit exportFinished(ok);
}

}  // namespace lobe::ui

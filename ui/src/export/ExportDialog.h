#pragma once
// The export dialog: `lobe export` (export/Exporter.h) for
// the open project: a preset, an optional scene profile and an output folder.
// The export runs on a worker thread with a copy of the project; the report
// (files, bytes and SE ratio before and after pruning) is shown when it ends.

#include <QDialog>
#include <QThread>
#include <nlohmann/json.hpp>

#include "lobe/project/Project.h"

class QCheckBox;
class QComboBox;
class QDialogButtonBox;
class QLineEdit;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;

namespace lobe::ui {

class ExportDialog : public QDialog {
  Q_OBJECT

 public:
  ExportDialog(const Project& project, QWidget* parent = nullptr);
  ~ExportDialog() override;

  void setPreset(const QString& name);  // exr, gltf, unity, unreal, godot
  void setSceneProfile(const QString& path);
  void setOutputDir(const QString& path);
  // Starts the export (as the Export button does); false if one is running.
  bool start();
  bool running() const { return worker_ != nullptr; }
  // The last export's report (export_report.json), null before one ends.
  const nlohmann::json& report() const { return report_; }
  QString errorMessage() const { return error_; }

 signals:
  void exportFinished(bool ok);  // (QDialog::finished(int) is the dialog's own)

 private:
  void done(bool ok, const QString& text, const nlohmann::json& report, const QString& error);

  Project project_;
  QComboBox* preset_;
  QLineEdit* scene_;
  QLineEdit* output_;
  QCheckBox* againstInput_;
  QPlainTextEdit* log_;
  QProgressBar* busy_;
  QPushButton* export_;
  QThread* worker_ = nullptr;
  nlohmann::json report_;
  QString error_;
};

}  // namespace lobe::ui

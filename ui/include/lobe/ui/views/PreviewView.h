#pragma once
// The 3D preview: the fitted material on a plane, sphere or cloth,
// drawn by gpu::Renderer (section 6.3) in the widget's own OpenGL 4.3 core
// context (adopted with gpu::GlContext::adoptCurrent), optionally beside the
// measured data rendered the same way (RenderMode::RawData). Drag orbits the
// camera, the wheel dollies, the light handles (or Shift / Ctrl + drag) move
// light 1 / light 2. Without GL 4.3 it shows a message instead.
//
// Frames are rendered offscreen in linear radiance, read back and shown
// through the document's exposure and gamma, so the preview matches the other
// views' tone curve. It shows the lobes that the lobe editor's solo and hide
// leave (StudioDocument::shownParams).

#include <QImage>
#include <QMetaObject>
#include <QOpenGLWidget>
#include <QPointF>
#include <QTimer>
#include <memory>
#include <utility>
#include <vector>

#include "lobe/gpu/Camera.h"
#include "lobe/synth/CoordinateSynthesis.h"

class QPainter;

namespace lobe {
struct Project;
}

namespace lobe::gpu {
class MaterialRenderer;
struct MeasuredData;
}  // namespace lobe::gpu

namespace lobe::ui {

class StudioDocument;

class PreviewView : public QOpenGLWidget {
  Q_OBJECT

 public:
  enum class MeshKind { Plane = 0, Sphere = 1, Cloth = 2 };
  enum class FittedMode { FilterThenReconstruct = 0, ReconstructThenFilter = 1 };
  struct Light {
    double elevationDeg, azimuthDeg;  // world: above the xz plane; about +y from +z towards +x
    double irradiance;
  };
  static constexpr int kMaxLights = 2;

  explicit PreviewView(StudioDocument* document, QWidget* parent = nullptr);
  ~PreviewView() override;

  // A 4.3 core profile with depth: what this widget asks for (main() makes it
  // the application's default so every context shares one format).
  static QSurfaceFormat requiredFormat();
  // Whether this display can give such a context (tried once, on a scratch
  // surface); if not, `why` says what it gave. Windows without it show a
  // message instead of the preview: a QOpenGLWidget on a platform without
  // OpenGL (offscreen, some remote displays) would take the window down.
  static bool openGlAvailable(QString* why = nullptr);

  void setMesh(MeshKind mesh);
  MeshKind mesh() const { return mesh_; }
  void setFittedMode(FittedMode mode);
  FittedMode fittedMode() const { return mode_; }
  // The measured-data render beside the fitted one.
  void setSideBySide(bool on);
  bool sideBySide() const { return sideBySide_; }
  void setLightCount(int n);  // 1..kMaxLights
  int lightCount() const { return lightCount_; }
  Light light(int i) const { return lights_[std::size_t(i)]; }
  void setLight(int i, const Light& light);
  void setTiling(double repeats);
  // Section 6.3's texture synthesis: the mesh shows a surface of N x N samples read
  // through the synthesized coordinate map S (synth/CoordinateSynthesis.h, from the
  // fitted parameters) instead of the tiled sample, at the same texel density
  // (the tiling still counts samples). The raw half stays the tiled measured data.
  // S is synthesized on a pool thread (a second or two for a 32 x 32 sample): the
  // preview shows tiling until it arrives (a parameter update of the same project
  // keeps the S shown until the new one arrives). A toggle, a surface size, a new
  // project or new parameters make a synthesis on its way stale: its S is dropped.
  void setSynthesis(bool on);
  bool synthesis() const { return synthesis_; }
  void setSurfaceSamples(int n);  // 2..16
  int surfaceSamples() const { return surfaceSamples_; }
  // True from the paint that starts a synthesis until its S arrives (or is dropped).
  bool synthesisRunning() const { return synthesisRunning_; }
  // The S the frames are rendered through (null: tiling).
  const synth::CoordinateMap* shownSynthesis() const { return shownSynthesis_.get(); }
  // Syntheses whose S arrived stale and was dropped.
  int droppedSyntheses() const { return droppedSyntheses_; }
  // The preview's S for a surface of samples x samples copies of a finest level of
  // width x height texels (texel-major parameters of `layout`, rounded to half as
  // the GPU holds them), what the pool thread computes.
  static synth::CoordinateMap surfaceSynthesis(const ParameterLayout& layout, int width, int height,
                                               std::vector<double> finest, int samples);
  gpu::Camera& camera() { return camera_; }
  void resetCamera();

  // Non-empty when the preview cannot render (no GL 4.3, a failed render).
  QString glProblem() const { return problem_; }
  QString glRenderer() const { return renderer_; }
  // The halves of the last frame, tone mapped (null when not rendered).
  QImage fittedFrame() const { return fittedFrame_; }
  QImage rawFrame() const { return rawFrame_; }
  // True while the measured data is being read (off the paint path).
  bool measuredLoading() const { return measuredLoading_; }
  // Paints that showed the last frame again (nothing shown had changed).
  int reusedFrames() const { return reusedFrames_; }

 signals:
  void statusMessage(const QString& text);
  void lightsChanged();
  // The S of the latest synthesis arrived (before the paint that uploads it).
  void synthesisArrived();

 protected:
  void initializeGL() override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  void storeCamera();
  void loadCamera();
  void releaseGl();
  void startMeasuredRead();
  void startSynthesis();
  // A synthesis on its way is stale; with showTiling the S shown goes too.
  void invalidateSynthesis(bool showTiling);
  void ensureResources();
  // The project with the lobes that solo and hide leave out at mu = 0.
  Project shownProject() const;
  // Everything a frame depends on: size, camera, lights, mesh, mode, tiling,
  // tone, and the version of the uploaded parameters and measured data.
  std::vector<double> frameKey() const;
  QImage renderHalf(bool raw, int width, int height);
  void paintFrame(QPainter& p, bool split, const QString& fittedNote, const QString& rawNote);
  void paintMessage(QPainter& p, const QRect& area, const QString& text) const;
  // Screen position (in the fitted half) of light i's handle; false if behind.
  bool handlePosition(int i, const QSize& half, QPointF& out) const;
  int handleAt(const QPointF& px) const;

  StudioDocument* document_;
  MeshKind mesh_ = MeshKind::Sphere;
  // The reference order by default: on the samples seen so far, filtering the
  // parameters of neighbouring texels whose lobes differ shows seams that the
  // data has not (docs/GUI.md); the paper's faster order is one click away.
  FittedMode mode_ = FittedMode::ReconstructThenFilter;
  bool sideBySide_ = true;
  int lightCount_ = 2;
  std::vector<Light> lights_;
  double tiling_ = 2.0;
  bool synthesis_ = false;
  int surfaceSamples_ = 4;
  bool synthesisDirty_ = true;
  bool synthesisShowsTiling_ = true;  // the next synthesis starts from tiling
  bool synthesisRunning_ = false;
  int synthesisRequest_ = 0, droppedSyntheses_ = 0;
  std::shared_ptr<const synth::CoordinateMap> synthesized_;     // arrived, not yet uploaded
  std::shared_ptr<const synth::CoordinateMap> shownSynthesis_;  // uploaded
  gpu::Camera camera_;

  // Everything on the GPU, in this widget's context (gpu/MaterialRenderer.h).
  std::unique_ptr<gpu::MaterialRenderer> scene_;
  MeshKind glMeshKind_ = MeshKind::Sphere;
  bool meshUploaded_ = false;
  bool parametersDirty_ = true, rawDirty_ = true;
  // The measured data read on a pool thread, until the next paint uploads it.
  std::shared_ptr<gpu::MeasuredData> measured_;
  int measuredRequest_ = 0;
  bool measuredLoading_ = false;
  QTimer parameterThrottle_;
  QString problem_, renderer_, rawProblem_;
  QImage fittedFrame_, rawFrame_;
  QImage composed_;                  // the last frame drawn, for a repaint without changes
  std::vector<double> composedKey_;  // its frameKey()
  int resourceVersion_ = 0, reusedFrames_ = 0;
  QMetaObject::Connection contextConnection_;

  QPointF lastPx_;
  int draggedLight_ = -1;  // -1: orbiting
  bool pressed_ = false;
  std::pair<double, double> shownTone_{0.0, 0.0};  // exposure, gamma drawn
};

}  // namespace lobe::ui

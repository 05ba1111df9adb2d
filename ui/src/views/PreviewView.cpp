// epoxy's GL header comes before Qt's (qopengl.h would pull in the system gl.h).
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/MaterialRenderer.h"
#include "lobe/gpu/Mesh.h"
#include "lobe/gpu/ParameterMips.h"
// clang-format off
#include "lobe/ui/views/PreviewView.h"
// clang-format on

#include <QCoreApplication>
#include <QMouseEvent>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QPainter>
#include <QPointer>
#include <QThreadPool>
#include <QWheelEvent>
#include <cmath>
#include <numbers>

#include "lobe/io/Input.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/ToneMap.h"
#include "lobe/util/Log.h"

namespace lobe::ui {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The CLI's default lights (RenderCommand.cpp): a key and a dimmer fill.
const PreviewView::Light kDefaultLights[PreviewView::kMaxLights] = {{45.0, 30.0, 1.0},
                                                                    {20.0, 210.0, 0.4}};
// The raw render holds every measured pair on the GPU (8 bytes a texel each,
// 4/3 for the mips); above this it is left out rather than exhausting memory.
constexpr double kMaxRawBytes = 1.5 * double(1 << 30);

Eigen::Vector3f lightDirection(const PreviewView::Light& l) {
  const double el = l.elevationDeg * kDeg, az = l.azimuthDeg * kDeg;
  return Eigen::Vector3f(float(std::cos(el) * std::sin(az)), float(std::sin(el)),
                         float(std::cos(el) * std::cos(az)));
}

gpu::Mesh meshOf(PreviewView::MeshKind kind) {
  switch (kind) {
    case PreviewView::MeshKind::Plane:
      return gpu::Mesh::plane();
    case PreviewView::MeshKind::Cloth:
      return gpu::Mesh::cloth();
    case PreviewView::MeshKind::Sphere:
      break;
  }
  return gpu::Mesh::sphere();
}

}  // namespace

PreviewView::PreviewView(StudioDocument* document, QWidget* parent)
    : QOpenGLWidget(parent),
      document_(document),
      lights_(std::begin(kDefaultLights), std::end(kDefaultLights)) {
  setFormat(requiredFormat());
  setMinimumSize(240, 180);
  setMouseTracking(true);
  resetCamera();
  parameterThrottle_.setSingleShot(true);
  // Live fits and drags change parameters often; re-upload (and rebuild the renderer) at most twice
  // a second.
  parameterThrottle_.setInterval(500);
  connect(&parameterThrottle_, &QTimer::timeout, this, [this] {
    parametersDirty_ = true;
    update();
  });
  connect(document_, &StudioDocument::projectChanged, this, [this] {
    parametersDirty_ = true;
    invalidateSynthesis(true);  // another project: no S of the last one on it
    update();
  });
  connect(document_, &StudioDocument::parametersChanged, this, [this] {
    if (!parameterThrottle_.isActive()) parameterThrottle_.start();
  });
  connect(document_, &StudioDocument::lobeVisibilityChanged, this, [this] {
    parametersDirty_ = true;
    update();
  });
  connect(document_, &StudioDocument::inputChanged, this, [this] {
    rawDirty_ = true;
    update();
  });
  // Only the tone curve changes the preview, not the BTF view's display mode.
  connect(document_, &StudioDocument::displayChanged, this, [this] {
    const std::pair<double, double> tone{document_->exposure(), document_->gamma()};
    if (tone == shownTone_) return;
    shownTone_ = tone;
    update();
  });
  connect(document_, &StudioDocument::cameraRestored, this, &PreviewView::loadCamera);
}

PreviewView::~PreviewView() {
  // ~QOpenGLWidget destroys the context after this body has run, when this is no
  // longer a PreviewView: the aboutToBeDestroyed handler must not run then.
  disconnect(contextConnection_);
  if (context()) {
    makeCurrent();
    releaseGl();
    doneCurrent();
  }
}

QSurfaceFormat PreviewView::requiredFormat() {
  QSurfaceFormat f;
  f.setVersion(4, 3);
  f.setProfile(QSurfaceFormat::CoreProfile);
  f.setDepthBufferSize(24);
  f.setRenderableType(QSurfaceFormat::OpenGL);
  return f;
}

bool PreviewView::openGlAvailable(QString* why) {
  static const QString problem = [] {
    QOpenGLContext context;
    context.setFormat(requiredFormat());
    if (!context.create()) return tr("this display offers no OpenGL context");
    QOffscreenSurface surface;
    surface.setFormat(context.format());
    surface.create();
    if (!surface.isValid() || !context.makeCurrent(&surface))
      return tr("no OpenGL context can be made current");
    const auto [major, minor] = context.format().version();
    const bool es = context.isOpenGLES();
    context.doneCurrent();
    if (es || major * 10 + minor < 43)
      return tr("this display gives %1 %2.%3")
          .arg(es ? "OpenGL ES" : "OpenGL")
          .arg(major)
          .arg(minor);
    return QString();
  }();
  if (why) *why = problem;
  return problem.isEmpty();
}

void PreviewView::releaseGl() {
  scene_.reset();
  meshUploaded_ = false;
  parametersDirty_ = rawDirty_ = true;
}

void PreviewView::resetCamera() {
  switch (mesh_) {
    case MeshKind::Plane:
      camera_ = gpu::Camera::orbit({0, 0, 0}, 3.2f, 0.0f, 55.0f);
      break;
    case MeshKind::Cloth:
      camera_ = gpu::Camera::orbit({0, 0, 0}, 3.6f, 15.0f, 10.0f);
      break;
    case MeshKind::Sphere:
      camera_ = gpu::Camera::orbit({0, 0, 0}, 3.2f, 0.0f, 8.0f);
      break;
  }
  storeCamera();
  update();
}

// The camera travels with the project (StudioDocument::cameraState).
void PreviewView::storeCamera() {
  const gpu::Camera& c = camera_;
  document_->setCameraState({c.eye.x(), c.eye.y(), c.eye.z(), c.target.x(), c.target.y(),
                             c.target.z(), c.up.x(), c.up.y(), c.up.z(), c.fovYDeg});
}

void PreviewView::loadCamera() {
  const std::vector<float>& v = document_->cameraState();
  if (v.size() != 10) return;
  camera_.eye = Eigen::Vector3f(v[0], v[1], v[2]);
  camera_.target = Eigen::Vector3f(v[3], v[4], v[5]);
  camera_.up = Eigen::Vector3f(v[6], v[7], v[8]);
  camera_.fovYDeg = v[9];
  update();
}

void PreviewView::setMesh(MeshKind mesh) {
  if (mesh == mesh_) return;
  mesh_ = mesh;
  resetCamera();
}

void PreviewView::setFittedMode(FittedMode mode) {
  mode_ = mode;
  update();
}

void PreviewView::setSideBySide(bool on) {
  sideBySide_ = on;
  update();
}

void PreviewView::setLightCount(int n) {
  lightCount_ = std::clamp(n, 1, kMaxLights);
  emit lightsChanged();
  update();
}

void PreviewView::setLight(int i, const Light& light) {
  Light l = light;
  l.elevationDeg = std::clamp(l.elevationDeg, -89.0, 89.0);
  l.azimuthDeg = std::fmod(l.azimuthDeg + 360.0, 360.0);
  lights_[std::size_t(i)] = l;
  emit lightsChanged();
  update();
}

void PreviewView::setTiling(double repeats) {
  tiling_ = std::max(0.1, repeats);
  update();
}

void PreviewView::setSynthesis(bool on) {
  synthesis_ = on;
  invalidateSynthesis(true);
  update();
}

void PreviewView::setSurfaceSamples(int n) {
  surfaceSamples_ = std::clamp(n, 2, 16);
  invalidateSynthesis(true);
  update();
}

void PreviewView::invalidateSynthesis(bool showTiling) {
  ++synthesisRequest_;
  synthesisRunning_ = false;
  synthesized_.reset();
  synthesisDirty_ = true;
  synthesisShowsTiling_ = synthesisShowsTiling_ || showTiling;
}

synth::CoordinateMap PreviewView::surfaceSynthesis(const ParameterLayout& layout, int width,
                                                   int height, std::vector<double> finest,
                                                   int samples) {
  const gpu::ParameterMips mips(layout, {gpu::ParameterMip{width, height, std::move(finest)}});
  const gpu::ParameterMip& f = mips.mip(0);
  synth::SynthesisSettings settings;
  settings.width = samples * f.width;
  settings.height = samples * f.height;
  return synth::synthesizeCoordinates(
      synth::appearanceFeatures(mips.layout(), f.width, f.height, f.params.data()), settings);
}

// Section 6.3's S takes a second or two: it is synthesized on a pool thread from a
// copy of the finest level, like the measured read below, and uploaded by the paint
// after it arrives, unless a newer request made it stale.
void PreviewView::startSynthesis() {
  const int request = ++synthesisRequest_;
  synthesisRunning_ = true;
  emit statusMessage(tr("Synthesizing the surface's coordinate map S (tiling until it is ready)"));
  const Project& p = document_->project();
  QPointer<PreviewView> self(this);
  QThreadPool::globalInstance()->start([self, request, layout = p.settings.layout(), w = p.width,
                                        h = p.height, params = p.params,
                                        samples = surfaceSamples_]() mutable {
    std::shared_ptr<const synth::CoordinateMap> map;
    QString problem;
    try {
      map = std::make_shared<const synth::CoordinateMap>(
          surfaceSynthesis(layout, w, h, std::move(params), samples));
    } catch (const std::exception& e) {
      problem = QString::fromUtf8(e.what());
    }
    QMetaObject::invokeMethod(
        qApp,
        [self, request, map, problem] {
          if (!self) return;
          if (request != self->synthesisRequest_) {
            ++self->droppedSyntheses_;
            return;
          }
          self->synthesisRunning_ = false;
          self->synthesized_ = map;
          emit self->synthesisArrived();
          if (!problem.isEmpty()) {
            log::warning("3D preview: synthesis: " + problem.toStdString());
            emit self->statusMessage(tr("Synthesis failed: %1").arg(problem));
          }
          self->update();
        },
        Qt::QueuedConnection);
  });
}

void PreviewView::initializeGL() {
  releaseGl();
  problem_.clear();
  const QSurfaceFormat f = context()->format();
  const auto [major, minor] = f.version();
  try {
    if (major * 10 + minor < 43 || context()->isOpenGLES())
      throw gpu::GpuUnavailable(
          QString("OpenGL 4.3 core is needed for the 3D preview; this display gives %1 %2.%3")
              .arg(context()->isOpenGLES() ? "OpenGL ES" : "OpenGL")
              .arg(major)
              .arg(minor)
              .toStdString());
    scene_ = gpu::MaterialRenderer::onCurrentContext();
    renderer_ = QString::fromStdString(scene_->glRenderer() + ", " + scene_->glVersion());
  } catch (const std::exception& e) {
    problem_ = QString::fromStdString(e.what());
    scene_.reset();
    log::warning(std::string("3D preview: ") + e.what());
  }
  // A floating dock moves this widget to another window: Qt then makes a new
  // context, and every GPU object must go with the old one.
  disconnect(contextConnection_);
  contextConnection_ = connect(context(), &QOpenGLContext::aboutToBeDestroyed, this, [this] {
    makeCurrent();
    releaseGl();
    doneCurrent();
  });
}

// Reading every measured pair can take seconds: it runs on a pool thread, and the
// data is uploaded by the paint after it arrives. A newer request (another input)
// makes an older one's result stale. It reads the document's texel store (the
// mapped file the views show), not the input again: a generated input would be
// generated a second time, an image folder decoded again.
void PreviewView::startMeasuredRead() {
  const int request = ++measuredRequest_;
  measuredLoading_ = true;
  const std::string input = document_->store().path();
  QPointer<PreviewView> self(this);
  QThreadPool::globalInstance()->start([self, request, input] {
    auto data = std::make_shared<gpu::MeasuredData>();
    QString problem;
    try {
      *data = gpu::MeasuredData::read(*io::openInput(input));
    } catch (const std::exception& e) {
      problem = QString::fromUtf8(e.what());
      data.reset();
    }
    QMetaObject::invokeMethod(
        qApp,
        [self, request, data, problem] {
          if (!self || request != self->measuredRequest_) return;
          self->measuredLoading_ = false;
          self->measured_ = data;
          self->rawProblem_ = problem;
          self->update();
        },
        Qt::QueuedConnection);
  });
}

Project PreviewView::shownProject() const {
  // Solo and hide in the lobe editor: every level with the lobes not shown at mu = 0.
  Project p = document_->project();
  document_->maskToShownLobes(p.params);
  for (ProjectLevel& level : p.levels) document_->maskToShownLobes(level.params);
  return p;
}

void PreviewView::ensureResources() {
  // Anything uploaded here changes what the next frame shows.
  if (parametersDirty_ || synthesisDirty_ || synthesized_ || (rawDirty_ && sideBySide_) ||
      measured_ || !meshUploaded_ || glMeshKind_ != mesh_)
    ++resourceVersion_;
  if (parametersDirty_) {
    if (document_->hasProject()) {
      const gpu::ParameterMips mips = gpu::ParameterMips::fromProject(shownProject());
      scene_->setParameters(&mips);
    } else {
      scene_->setParameters(nullptr);
    }
    parametersDirty_ = false;
    // The renderer keeps the S shown where it fits the new parameters' size.
    if (!scene_->hasSynthesis()) shownSynthesis_.reset();
    invalidateSynthesis(false);
  }
  if (synthesisDirty_) {
    const bool wanted = synthesis_ && document_->hasProject();
    if (synthesisShowsTiling_ || !wanted) {
      scene_->setSynthesis(nullptr);
      shownSynthesis_.reset();
    }
    synthesisShowsTiling_ = false;
    if (wanted) startSynthesis();
    synthesisDirty_ = false;
    scene_->prepare();
  }
  if (synthesized_) {
    scene_->setSynthesis(synthesized_.get());
    shownSynthesis_ = std::move(synthesized_);
    scene_->prepare();
  }
  if (rawDirty_ && sideBySide_) {
    scene_->clearMeasured();
    measured_.reset();
    rawProblem_.clear();
    if (document_->hasInput()) {
      const double bytes = double(document_->width()) * document_->height() *
                           document_->sampling().pairCount() * 8.0 * 4.0 / 3.0;
      if (bytes > kMaxRawBytes)
        rawProblem_ = tr("The measured data (%1 GiB on the GPU) is too large for the raw preview")
                          .arg(bytes / double(1 << 30), 0, 'f', 1);
      else
        startMeasuredRead();
    }
    rawDirty_ = false;
  }
  if (measured_) {
    scene_->setMeasured(*measured_);
    measured_.reset();  // the GPU holds it now
    scene_->prepare();
  }
  if (!meshUploaded_ || glMeshKind_ != mesh_) {
    scene_->setMesh(meshOf(mesh_));
    glMeshKind_ = mesh_;
    meshUploaded_ = true;
  }
}

QImage PreviewView::renderHalf(bool raw, int width, int height) {
  std::vector<gpu::DirectionalLight> lights;
  for (int i = 0; i < lightCount_; ++i)
    lights.push_back({lightDirection(lights_[std::size_t(i)]),
                      Eigen::Vector3f::Constant(float(lights_[std::size_t(i)].irradiance))});
  gpu::RenderOptions options;
  options.mode = raw ? gpu::RenderMode::RawData : gpu::RenderMode(int(mode_));
  // Through S the mesh's uv spans the surface (N x N samples): as many texels per
  // pixel as the tiled sample at the same tiling.
  const double repeats = scene_->hasSynthesis() ? tiling_ / surfaceSamples_ : tiling_;
  const std::vector<float> rgb = scene_->renderScene(width, height, camera_, lights, options,
                                                     Eigen::Vector2f::Constant(float(repeats)));
  QImage image(width, height, QImage::Format_RGB32);
  const ToneMap tone = ToneMap::of(*document_);
  for (int y = 0; y < height; ++y) {
    auto* line = reinterpret_cast<QRgb*>(image.scanLine(y));
    const float* src = rgb.data() + std::size_t(y) * width * 3;
    for (int x = 0; x < width; ++x)
      line[x] = tone.rgb(Eigen::Vector3d(src[3 * x], src[3 * x + 1], src[3 * x + 2]));
  }
  return image;
}

void PreviewView::paintMessage(QPainter& p, const QRect& area, const QString& text) const {
  p.setPen(QColor(190, 190, 190));
  p.drawText(area.adjusted(16, 16, -16, -16), Qt::AlignCenter | Qt::TextWordWrap, text);
}

std::vector<double> PreviewView::frameKey() const {
  std::vector<double> k = {double(width()),          double(height()),
                           devicePixelRatioF(),      double(int(mesh_)),
                           double(int(mode_)),       double(sideBySide_),
                           double(lightCount_),      tiling_,
                           document_->exposure(),    document_->gamma(),
                           double(measuredLoading_), double(resourceVersion_),
                           double(synthesis_),       double(surfaceSamples_)};
  for (const Light& l : lights_) k.insert(k.end(), {l.elevationDeg, l.azimuthDeg, l.irradiance});
  for (const Eigen::Vector3f& v : {camera_.eye, camera_.target, camera_.up})
    k.insert(k.end(), {double(v.x()), double(v.y()), double(v.z())});
  k.push_back(double(camera_.fovYDeg));
  return k;
}

void PreviewView::paintGL() {
  // A paint that nothing shown has changed for (a repaint the window asked
  // for) shows the last frame again: on a software GL a render takes a second.
  const bool resourcesPending = parametersDirty_ || synthesisDirty_ || synthesized_ ||
                                (rawDirty_ && sideBySide_) || measured_ || !meshUploaded_ ||
                                glMeshKind_ != mesh_;
  if (!composed_.isNull() && !resourcesPending && composedKey_ == frameKey()) {
    ++reusedFrames_;
    QPainter gl(this);
    gl.drawImage(rect(), composed_);
    return;
  }
  const qreal dpr = devicePixelRatioF();
  const int w = std::max(1, int(width() * dpr)), h = std::max(1, int(height() * dpr));
  const bool split = sideBySide_;
  const int halfW = split ? std::max(1, w / 2) : w;
  fittedFrame_ = rawFrame_ = QImage();
  QString fittedNote, rawNote;
  if (scene_ && problem_.isEmpty()) {
    // Errors Qt's own drawing left behind are not ours: clear them so that the
    // checks in gpu/ report only what it did.
    scene_->discardPendingErrors();
    try {
      ensureResources();
      if (scene_->hasParameters())
        fittedFrame_ = renderHalf(false, halfW, h);
      else
        fittedNote = document_->hasInput()
                         ? tr("No fitted project yet: run a fit (F5) or open a .lobe")
                         : tr("Open a BTF or a project to preview it");
      if (split) {
        if (scene_->hasMeasured())
          rawFrame_ = renderHalf(true, halfW, h);
        else
          rawNote = !rawProblem_.isEmpty() ? rawProblem_
                    : measuredLoading_     ? tr("Reading the measured data\u2026")
                                           : tr("No measured data open");
      }
    } catch (const std::exception& e) {
      problem_ = tr("The 3D preview failed: %1").arg(QString::fromUtf8(e.what()));
      log::warning("3D preview: " + problem_.toStdString());
    }
    // Hand the GL state back as QPainter expects it.
    scene_->restoreHostState(defaultFramebufferObject(), w, h);
  }
  // Everything is composed on a raster image and drawn onto the GL surface as
  // one picture: text drawn by the GL paint engine would leave a glyph cache in
  // this context that Qt's font engines later free after the context is gone.
  QImage frame(w, h, QImage::Format_RGB32);
  frame.setDevicePixelRatio(dpr);
  {
    QPainter p(&frame);
    paintFrame(p, split, fittedNote, rawNote);
  }
  QPainter gl(this);
  gl.drawImage(rect(), frame);
  // Kept only for a frame of a working scene: a problem's message is cheap to draw.
  composed_ = scene_ && problem_.isEmpty() ? frame : QImage();
  composedKey_ = frameKey();
}

void PreviewView::paintFrame(QPainter& p, bool split, const QString& fittedNote,
                             const QString& rawNote) {
  p.fillRect(rect(), QColor(20, 20, 23));
  if (!problem_.isEmpty() || !scene_) {
    paintMessage(p, rect(),
                 (problem_.isEmpty() ? tr("No OpenGL context") : problem_) +
                     tr("\n\nThe other views work without it; `lobe render` renders offscreen."));
    return;
  }
  const QRectF left(0, 0, split ? width() / 2.0 : width(), height());
  const QRectF right(width() / 2.0, 0, width() / 2.0, height());
  if (!fittedFrame_.isNull())
    p.drawImage(left, fittedFrame_);
  else
    paintMessage(p, left.toRect(), fittedNote);
  if (split) {
    if (!rawFrame_.isNull())
      p.drawImage(right, rawFrame_);
    else
      paintMessage(p, right.toRect(), rawNote);
    p.setPen(QPen(QColor(70, 70, 76), 1.0));
    p.drawLine(right.topLeft(), right.bottomLeft());
  }
  p.setRenderHint(QPainter::Antialiasing, true);
  p.setPen(QColor(220, 220, 220));
  const QString modeName = mode_ == FittedMode::FilterThenReconstruct
                               ? tr("filter \u2192 reconstruct")
                               : tr("reconstruct \u2192 filter");
  p.drawText(left.adjusted(8, 6, -8, -6), Qt::AlignTop | Qt::AlignLeft,
             tr("Fitted (%1)").arg(modeName));
  if (split)
    p.drawText(right.adjusted(8, 6, -8, -6), Qt::AlignTop | Qt::AlignLeft,
               tr("Measured (9 nearest pairs)"));
  // Light handles, on each half.
  const QColor handle[kMaxLights] = {QColor(255, 214, 10), QColor(255, 140, 60)};
  for (int half = 0; half < (split ? 2 : 1); ++half)
    for (int i = 0; i < lightCount_; ++i) {
      QPointF c;
      if (!handlePosition(i, left.size().toSize(), c)) continue;
      c += QPointF(half * right.left(), 0);
      p.setPen(QPen(QColor(0, 0, 0, 180), 3.0));
      p.setBrush(handle[i]);
      p.drawEllipse(c, 7.0, 7.0);
      p.setPen(QColor(20, 20, 20));
      p.drawText(QRectF(c.x() - 7, c.y() - 7, 14, 14), Qt::AlignCenter, QString::number(i + 1));
    }
  p.setPen(QColor(150, 150, 150));
  p.drawText(
      QRectF(8, height() - 22, width() - 16, 18), Qt::AlignLeft | Qt::AlignVCenter,
      tr("drag: orbit   wheel: zoom   drag a numbered handle (or Shift/Ctrl+drag): light 1/2"));
}

bool PreviewView::handlePosition(int i, const QSize& half, QPointF& out) const {
  const float aspect = float(half.width()) / float(std::max(1, half.height()));
  const Eigen::Vector3f d = lightDirection(lights_[std::size_t(i)]);
  const Eigen::Vector3f p = camera_.target + d * 1.2f;
  const Eigen::Vector4f clip =
      camera_.projection(aspect) * camera_.view() * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f);
  if (clip.w() <= 1e-4f) return false;
  const Eigen::Vector3f ndc = clip.head<3>() / clip.w();
  out = QPointF((ndc.x() * 0.5 + 0.5) * half.width(), (0.5 - ndc.y() * 0.5) * half.height());
  return true;
}

int PreviewView::handleAt(const QPointF& px) const {
  const QSize half(sideBySide_ ? width() / 2 : width(), height());
  QPointF local = px;
  if (sideBySide_ && px.x() >= width() / 2.0) local.rx() -= width() / 2.0;
  for (int i = 0; i < lightCount_; ++i) {
    QPointF c;
    if (handlePosition(i, half, c) && QLineF(c, local).length() <= 10.0) return i;
  }
  return -1;
}

void PreviewView::mousePressEvent(QMouseEvent* e) {
  pressed_ = true;
  lastPx_ = e->position();
  draggedLight_ = handleAt(e->position());
  if (draggedLight_ < 0 && (e->modifiers() & Qt::ShiftModifier)) draggedLight_ = 0;
  if (draggedLight_ < 0 && (e->modifiers() & Qt::ControlModifier) && lightCount_ > 1)
    draggedLight_ = 1;
}

void PreviewView::mouseMoveEvent(QMouseEvent* e) {
  if (!pressed_) {
    setCursor(handleAt(e->position()) >= 0 ? Qt::OpenHandCursor : Qt::ArrowCursor);
    return;
  }
  const QPointF d = e->position() - lastPx_;
  lastPx_ = e->position();
  if (draggedLight_ >= 0) {
    Light l = lights_[std::size_t(draggedLight_)];
    l.azimuthDeg += d.x() * 0.5;
    l.elevationDeg -= d.y() * 0.5;
    setLight(draggedLight_, l);
    emit statusMessage(tr("Light %1: elevation %2\u00b0, azimuth %3\u00b0")
                           .arg(draggedLight_ + 1)
                           .arg(lights_[std::size_t(draggedLight_)].elevationDeg, 0, 'f', 1)
                           .arg(lights_[std::size_t(draggedLight_)].azimuthDeg, 0, 'f', 1));
  } else {
    camera_.orbitBy(float(-d.x() * 0.4), float(d.y() * 0.4));
    storeCamera();
    update();
  }
}

void PreviewView::mouseReleaseEvent(QMouseEvent*) {
  pressed_ = false;
  draggedLight_ = -1;
}

void PreviewView::wheelEvent(QWheelEvent* e) {
  const double steps = e->angleDelta().y() / 120.0;
  camera_.dolly(float(std::pow(0.9, steps)));
  storeCamera();
  update();
  e->accept();
}

}  // namespace lobe::ui

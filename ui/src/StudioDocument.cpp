#include "lobe/ui/StudioDocument.h"

#include <algorithm>
#include <cmath>

#include "lobe/io/Input.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/util/Error.h"

namespace lobe::ui {

StudioDocument::StudioDocument(QObject* parent) : QObject(parent) {
  connect(&undo_, &QUndoStack::cleanChanged, this, [this](bool clean) { setModified(!clean); });
}

// ~QUndoStack emits cleanChanged while this is being destroyed, and the handler
// would emit modifiedChanged to observers that may be half-destroyed themselves
// (the main window, whose child this is).
StudioDocument::~StudioDocument() {
  undo_.disconnect(this);
}

void StudioDocument::requireIdle(const char* what) const {
  if (busy_) throw InputError(std::string(what) + ": a fit is running; cancel it first");
}

void StudioDocument::openInput(const QString& spec, bool keepProject) {
  requireIdle("open");
  installInput(prepareInput(spec), keepProject);
}

StudioDocument::PreparedInput StudioDocument::prepareInput(
    const QString& spec, std::function<bool(std::size_t, std::size_t)> progress) {
  const auto source = io::openInput(spec.toStdString());
  StoreBuildOptions options;
  options.progress = std::move(progress);
  TexelStore finest = io::inputStore(*source, options);
  const auto [lo, hi] = finest.valueRange();
  PreparedInput p;
  p.spec = spec;
  p.pyramid = std::make_shared<Pyramid>(Pyramid::build(std::move(finest)));
  p.inputMax = std::max(std::abs(double(lo)), std::abs(double(hi)));
  return p;
}

void StudioDocument::installInput(PreparedInput prepared, bool keepProject) {
  requireIdle("open");
  // Nothing threw while preparing: the document changes only now.
  pyramid_ = std::move(prepared.pyramid);
  inputMax_ = prepared.inputMax;
  inputSpec_ = prepared.spec;
  picked_ = -1;
  selection_ = {};
  light_ = std::clamp(light_, 0, sampling().lightCount() - 1);
  view_ = std::clamp(view_, 0, sampling().viewCount() - 1);
  if (!keepProject && project_) closeProject();
  emit inputChanged();
  emit pickedTexelChanged(-1);
  emit selectionChanged({});
  emit pairChanged(light_, view_);
}

std::vector<float> StudioDocument::rawAbrdf(int texel) const {
  std::vector<float> rho(store().stride());
  store().abrdf(texel, rho.data());
  return rho;
}

std::vector<double> StudioDocument::texelParams(int texel) const {
  const int n = layout().size();
  const auto first = project_->params.begin() + std::ptrdiff_t(texel) * n;
  return {first, first + n};
}

std::vector<float> StudioDocument::fittedAbrdf(int texel) const {
  const ParameterLayout L = layout();
  const std::vector<double> x = texelParams(texel);
  const Sampling& S = sampling();
  std::vector<float> out(std::size_t(S.pairCount()) * Btf::kChannels);
  for (int k = 0; k < S.pairCount(); ++k) {
    const Eigen::Vector3d rgb = model::evaluate(L, x.data(), S.light(k).w, S.view(k).w);  // Eq. (8)
    for (int c = 0; c < Btf::kChannels; ++c) out[std::size_t(k) * 3 + c] = float(rgb[c]);
  }
  return out;
}

double StudioDocument::texelSeRatioPercent(int texel) const {
  const std::vector<float> raw = rawAbrdf(texel), fit = fittedAbrdf(texel);
  const Sampling& S = sampling();
  double num = 0.0, den = 0.0;
  for (int k = 0; k < S.pairCount(); ++k)
    for (int c = 0; c < Btf::kChannels; ++c) {
      const std::size_t i = std::size_t(k) * 3 + c;
      const double d = double(raw[i]) - double(fit[i]);
      num += S.weight(k) * d * d;
      den += S.weight(k) * double(raw[i]) * double(raw[i]);
    }
  return den > 0.0 ? 100.0 * num / den : 0.0;
}

void StudioDocument::setProject(Project project, bool keepHistory) {
  keepLobeVisibilityFor(project.settings.lobes);
  project_ = std::move(project);
  if (!keepHistory) {
    undo_.clear();
    undo_.setClean();
  }
  setModified(true);
  emit projectChanged();
}

void StudioDocument::setTexelParams(const QVector<int>& texels, const std::vector<double>& packed) {
  const std::size_t n = std::size_t(layout().size());
  if (packed.size() != n * std::size_t(texels.size()))
    throw WorkError("setTexelParams: " + std::to_string(packed.size()) + " values for " +
                    std::to_string(texels.size()) + " texels of " + std::to_string(n));
  for (qsizetype i = 0; i < texels.size(); ++i)
    std::copy_n(packed.begin() + std::ptrdiff_t(i * n), n,
                project_->params.begin() + std::ptrdiff_t(texels[i]) * std::ptrdiff_t(n));
  emit parametersChanged(texels);
}

void StudioDocument::closeProject() {
  requireIdle("close");
  keepLobeVisibilityFor(0);
  project_.reset();
  projectPath_.clear();
  undo_.clear();
  setModified(false);
  emit projectChanged();
}

void StudioDocument::openProject(const QString& path) {
  requireIdle("open");
  Project p = loadProject(path.toStdString());
  if (!hasInput() || inputSpec_.toStdString() != p.input)
    openInput(QString::fromStdString(p.input), /*keepProject=*/false);
  adoptProject(path, std::move(p));
}

void StudioDocument::adoptProject(const QString& path, Project p) {
  requireIdle("open");
  if (store().width() != p.width || store().height() != p.height)
    throw InputError(path.toStdString() + ": fitted at " + std::to_string(p.width) + "x" +
                     std::to_string(p.height) + ", its input " + p.input + " is " +
                     std::to_string(store().width()) + "x" + std::to_string(store().height()));
  keepLobeVisibilityFor(p.settings.lobes);
  project_ = std::move(p);
  projectPath_ = path;
  undo_.clear();
  undo_.setClean();
  setModified(false);
  emit projectChanged();
  if (project_->studio.contains("view")) applyViewState(project_->studio["view"]);
}

void StudioDocument::saveProject(const QString& path) {
  project_->studio["view"] = viewState();
  lobe::saveProject(path.toStdString(), *project_);
  projectPath_ = path;
  undo_.setClean();
  setModified(false);
}

bool StudioDocument::showsEveryLobe() const {
  if (!hasProject()) return true;
  for (int j = 0; j < layout().J; ++j)
    if (!lobeShown(j)) return false;
  return true;
}

void StudioDocument::setLobeSoloed(int j, bool on) {
  if (on == solo_.contains(j)) return;
  on ? void(solo_.insert(j)) : void(solo_.remove(j));
  emit lobeVisibilityChanged();
}

void StudioDocument::setLobeHidden(int j, bool on) {
  if (on == hidden_.contains(j)) return;
  on ? void(hidden_.insert(j)) : void(hidden_.remove(j));
  emit lobeVisibilityChanged();
}

void StudioDocument::showEveryLobe() {
  if (solo_.isEmpty() && hidden_.isEmpty()) return;
  solo_.clear();
  hidden_.clear();
  emit lobeVisibilityChanged();
}

void StudioDocument::keepLobeVisibilityFor(int lobes) {
  if (project_ && project_->settings.lobes == lobes) return;
  showEveryLobe();
}

std::vector<double> StudioDocument::shownParams(int texel) const {
  std::vector<double> x = texelParams(texel);
  maskToShownLobes(x);
  return x;
}

void StudioDocument::maskToShownLobes(std::vector<double>& packed) const {
  if (showsEveryLobe()) return;
  const ParameterLayout L = layout();
  for (std::size_t t = 0; t + std::size_t(L.size()) <= packed.size(); t += std::size_t(L.size()))
    for (int j = 0; j < L.J; ++j)
      if (!lobeShown(j))
        for (int c = 0; c < 3; ++c) packed[t + std::size_t(L.mu(j, c))] = 0.0;
}

void StudioDocument::setModified(bool modified) {
  if (modified == modified_) return;
  modified_ = modified;
  emit modifiedChanged(modified);
}

void StudioDocument::setBusy(bool busy) {
  if (busy == busy_) return;
  busy_ = busy;
  emit busyChanged(busy);
}

void StudioDocument::setPickedTexel(int texel) {
  if (texel == picked_) return;
  picked_ = texel;
  emit pickedTexelChanged(texel);
}

void StudioDocument::setSelection(const QRect& region) {
  const QRect r = region.normalized().intersected(QRect(0, 0, width(), height()));
  if (r == selection_) return;
  selection_ = r;
  emit selectionChanged(r);
}

QVector<int> StudioDocument::editTargets() const {
  QVector<int> t;
  if (!selection_.isEmpty()) {
    for (int y = selection_.top(); y <= selection_.bottom(); ++y)
      for (int x = selection_.left(); x <= selection_.right(); ++x) t.push_back(y * width() + x);
  } else if (picked_ >= 0) {
    t.push_back(picked_);
  }
  return t;
}

void StudioDocument::setPair(int lightIndex, int viewIndex) {
  if (lightIndex == light_ && viewIndex == view_) return;
  light_ = lightIndex;
  view_ = viewIndex;
  emit pairChanged(light_, view_);
}

void StudioDocument::setDisplayMode(DisplayMode mode) {
  if (mode == mode_) return;
  mode_ = mode;
  emit displayChanged();
}

void StudioDocument::setExposure(double stops) {
  exposure_ = stops;
  emit displayChanged();
}

void StudioDocument::setGamma(double gamma) {
  gamma_ = gamma;
  emit displayChanged();
}

void StudioDocument::setDifferenceGain(double gain) {
  differenceGain_ = gain;
  emit displayChanged();
}

}  // namespace lobe::ui

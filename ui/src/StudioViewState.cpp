// The part of StudioDocument that a project keeps of the view (docs/FORMATS.md,
// "studio"): what was picked and how it was shown, so a reopened project looks
// as it was left.

#include <algorithm>

#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {

namespace {

const char* const kModeNames[4] = {"raw", "fitted", "difference", "error"};

}  // namespace

nlohmann::json StudioDocument::viewState() const {
  nlohmann::json v = {
      {"picked_texel", picked_},           {"light", light_},       {"view", view_},
      {"mode", kModeNames[int(mode_)]},    {"exposure", exposure_}, {"gamma", gamma_},
      {"difference_gain", differenceGain_}};
  if (!selection_.isEmpty())
    v["selection"] = {selection_.x(), selection_.y(), selection_.width(), selection_.height()};
  if (camera_.size() == 10) v["camera"] = camera_;
  return v;
}

void StudioDocument::applyViewState(const nlohmann::json& v) {
  if (!v.is_object() || !hasInput()) return;
  const int texels = width() * height();
  const int picked = v.value("picked_texel", -1);
  if (picked >= 0 && picked < texels) setPickedTexel(picked);
  if (const auto s = v.value("selection", std::vector<int>{}); s.size() == 4)
    setSelection(QRect(s[0], s[1], s[2], s[3]));
  const int light = v.value("light", light_), view = v.value("view", view_);
  if (light >= 0 && light < sampling().lightCount() && view >= 0 && view < sampling().viewCount())
    setPair(light, view);
  const std::string mode = v.value("mode", std::string());
  for (int m = 0; m < 4; ++m)
    if (mode == kModeNames[m]) setDisplayMode(DisplayMode(m));
  setExposure(v.value("exposure", exposure_));
  // The view's spin boxes bound these; a hand-edited file may not.
  setGamma(std::clamp(v.value("gamma", gamma_), 0.2, 5.0));
  setDifferenceGain(std::clamp(v.value("difference_gain", differenceGain_), 1.0, 1024.0));
  if (const auto c = v.value("camera", std::vector<float>{}); c.size() == 10) {
    camera_ = c;
    emit cameraRestored();
  }
}

void StudioDocument::setErrorMap(const QVector<float>& errors) {
  if (!project_ || errors.size() != qsizetype(width()) * height()) return;
  project_->errorMap.assign(errors.begin(), errors.end());
}

}  // namespace lobe::ui

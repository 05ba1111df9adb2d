#pragma once
// The "large surface" view (docs/GUI.md): the BTF at the document's (light, view)
// pair over a surface of N x N samples, plain tiling on the left and through
// section 6.3's synthesized coordinate map S on the right
// (synth/CoordinateSynthesis.h), so that what synthesis buys shows at once. Each
// surface texel is the measured texel that the map names (exact: no filtering);
// S comes from the project's fitted parameters, or from 81 measured pairs when
// there is no project. Drawn on the CPU; no OpenGL.

#include <QImage>
#include <QWidget>
#include <optional>

#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::ui {

class StudioDocument;

class LargeSurfaceView : public QWidget {
  Q_OBJECT

 public:
  explicit LargeSurfaceView(StudioDocument* document, QWidget* parent = nullptr);

  int samplesAcross() const { return samples_; }
  std::uint64_t seed() const { return seed_; }
  // The repetition metric of both halves at the current pair (the normalised
  // autocorrelation of the luminance at the sample period; tiling: 1).
  double tiledRepetition() const { return tiledRepetition_; }
  double synthesizedRepetition() const { return synthesizedRepetition_; }
  QSize sizeHint() const override { return {640, 360}; }

 public slots:
  void setSamplesAcross(int n);  // 2..16
  void setSeed(int seed);

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  void invalidateMap();
  void rebuild();

  StudioDocument* document_;
  int samples_ = 4;
  std::uint64_t seed_ = 1;
  std::optional<synth::CoordinateMap> map_;  // none: to be synthesized
  QImage tiled_, synthesized_;
  double tiledRepetition_ = 0.0, synthesizedRepetition_ = 0.0;
  bool dirty_ = true;
};

}  // namespace lobe::ui

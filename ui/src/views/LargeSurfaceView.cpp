#include "lobe/ui/views/LargeSurfaceView.h"

#include <QPainter>
#include <algorithm>

#include "lobe/btf/TexelStore.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/ToneMap.h"

namespace lobe::ui {

LargeSurfaceView::LargeSurfaceView(StudioDocument* document, QWidget* parent)
    : QWidget(parent), document_(document) {
  setObjectName("largeSurfaceView");
  setMinimumSize(240, 140);
  connect(document_, &StudioDocument::inputChanged, this, &LargeSurfaceView::invalidateMap);
  connect(document_, &StudioDocument::projectChanged, this, &LargeSurfaceView::invalidateMap);
  auto redraw = [this] {
    dirty_ = true;
    update();
  };
  connect(document_, &StudioDocument::pairChanged, this, redraw);
  connect(document_, &StudioDocument::displayChanged, this, redraw);
}

void LargeSurfaceView::setSamplesAcross(int n) {
  samples_ = std::clamp(n, 2, 16);
  invalidateMap();
}

void LargeSurfaceView::setSeed(int seed) {
  seed_ = std::uint64_t(std::max(0, seed));
  invalidateMap();
}

void LargeSurfaceView::invalidateMap() {
  map_.reset();
  dirty_ = true;
  update();
}

void LargeSurfaceView::rebuild() {
  dirty_ = false;
  tiled_ = synthesized_ = QImage();
  if (!document_->hasInput()) return;
  const TexelStore& store = document_->store();
  const int W = store.width(), H = store.height();
  if (!map_) {
    synth::SynthesisSettings s;
    s.width = samples_ * W;
    s.height = samples_ * H;
    s.seed = seed_;
    if (document_->hasProject() && document_->project().width == W &&
        document_->project().height == H) {
      const gpu::ParameterMips mips = gpu::ParameterMips::fromProject(document_->project());
      map_ = synth::synthesizeCoordinates(
          synth::appearanceFeatures(mips.layout(), W, H, mips.mip(0).params.data()), s);
    } else {  // 81 measured pairs spread over the sampling
      const int K = store.sampling().pairCount(), step = std::max(1, K / 81);
      std::vector<int> picked;
      for (int k = 0; k < K && int(picked.size()) < 81; k += step) picked.push_back(k);
      const int inputs = 3 * int(picked.size());
      std::vector<double> rows(std::size_t(W) * H * inputs);
      std::vector<float> pair(std::size_t(W) * H * 3);
      for (std::size_t i = 0; i < picked.size(); ++i) {
        store.readPair(picked[i], pair.data());
        for (int t = 0; t < W * H; ++t)
          for (int c = 0; c < 3; ++c) rows[std::size_t(t) * inputs + 3 * i + c] = pair[3 * t + c];
      }
      map_ = synth::synthesizeCoordinates(synth::principalFeatures(W, H, inputs, rows), s);
    }
  }
  std::vector<float> pair(std::size_t(W) * H * 3);
  store.readPair(store.sampling().pairIndex(document_->lightIndex(), document_->viewIndex()),
                 pair.data());
  const synth::CoordinateMap tiledMap = synth::tiledCoordinates(W, H, map_->width, map_->height);
  const ToneMap tone = ToneMap::of(*document_);
  const synth::CoordinateMap* synthesized = &*map_;
  for (const synth::CoordinateMap* m : {&tiledMap, synthesized}) {
    QImage image(m->width, m->height, QImage::Format_RGB32);
    std::vector<float> luminance(std::size_t(m->width) * m->height);
    for (int y = 0; y < m->height; ++y) {
      auto* line = reinterpret_cast<QRgb*>(image.scanLine(y));
      for (int x = 0; x < m->width; ++x) {
        const float* v = pair.data() + (std::size_t(m->y(x, y)) * W + m->x(x, y)) * 3;
        line[x] = tone.rgb(Eigen::Vector3d(v[0], v[1], v[2]));
        luminance[std::size_t(y) * m->width + x] = 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2];
      }
    }
    const double r = synth::periodAutocorrelation(luminance, m->width, m->height, W, H);
    if (m == &tiledMap) {
      tiled_ = image;
      tiledRepetition_ = r;
    } else {
      synthesized_ = image;
      synthesizedRepetition_ = r;
    }
  }
}

void LargeSurfaceView::paintEvent(QPaintEvent*) {
  if (dirty_) rebuild();
  QPainter p(this);
  p.fillRect(rect(), QColor(40, 40, 40));
  p.setPen(QColor(200, 200, 200));
  if (tiled_.isNull()) {
    p.drawText(rect(), Qt::AlignCenter, tr("Open a BTF to see it over a large surface"));
    return;
  }
  const int gap = 8, caption = 20;
  const int side = std::min((width() - 3 * gap) / 2, height() - caption - 2 * gap);
  if (side < 8) return;
  const QString captions[2] = {
      tr("Tiled %1 \u00d7 %1 (repetition %2)").arg(samples_).arg(tiledRepetition_, 0, 'f', 2),
      tr("Synthesized S (repetition %1)").arg(synthesizedRepetition_, 0, 'f', 2)};
  const QImage* images[2] = {&tiled_, &synthesized_};
  for (int i = 0; i < 2; ++i) {
    const QRect target(gap + i * (side + gap), gap + caption, side, side);
    p.drawImage(target, *images[i]);  // nearest: every surface texel shows
    p.drawText(QRect(target.left(), gap, side, caption), Qt::AlignLeft | Qt::AlignVCenter,
               captions[i]);
  }
}

}  // namespace lobe::ui

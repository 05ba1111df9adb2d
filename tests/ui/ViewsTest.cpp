// The BTF view and the slice views show core's values: @default is
// opened through the main window, a texel picked, and every number a view
// reports or draws is checked against the store (raw rho) and
// model::evaluate (fitted rho^) computed here, independently of the views.

#include <Eigen/Geometry>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QTest>
#include <cmath>
#include <numbers>

#include <QDockWidget>
#include "UiTestUtil.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/ui/MainWindow.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/BtfView.h"
#include "lobe/ui/views/DirectionPicker.h"
#include "lobe/ui/views/GreatCirclePlot.h"
#include "lobe/ui/views/HemisphereView.h"
#include "lobe/ui/views/SliceView.h"
#include "lobe/ui/views/ToneMap.h"

using namespace lobe;
using namespace lobe::ui;
using Content = HemisphereView::Content;

namespace {

// rho_t(k) straight from the half-float store.
Eigen::Vector3d storeValue(const TexelStore& store, int texel, int k) {
  const Imath::half* h = store.abrdf(texel) + std::size_t(k) * 3;
  return {double(float(h[0])), double(float(h[1])), double(float(h[2]))};
}

bool sameColour(QRgb a, QRgb b, int tolerance = 1) {
  return std::abs(qRed(a) - qRed(b)) <= tolerance && std::abs(qGreen(a) - qGreen(b)) <= tolerance &&
         std::abs(qBlue(a) - qBlue(b)) <= tolerance;
}

QString describe(QRgb c) {
  return QString("(%1, %2, %3)").arg(qRed(c)).arg(qGreen(c)).arg(qBlue(c));
}

void sendMouse(QWidget* w, QEvent::Type type, Qt::MouseButton button, Qt::MouseButtons buttons,
               const QPointF& pos) {
  QMouseEvent e(type, pos, w->mapToGlobal(pos), button, buttons, Qt::NoModifier);
  QCoreApplication::sendEvent(w, &e);
}

// Pixels of a disc away from what is drawn over the content: the grid
// (theta 30/60 circles, four diameters, the rim) and the markers.
bool clearOfOverlays(const HemisphereMapping& m, const QPointF& px,
                     const std::vector<QPointF>& markers) {
  const QPointF uv = m.discFromPixel(px);
  const double r = std::hypot(uv.x(), uv.y()) * m.radiusPx();
  if (r > m.radiusPx() - 4) return false;
  for (double ring : {1.0 / 3.0, 2.0 / 3.0})
    if (std::abs(r - ring * m.radiusPx()) < 3) return false;
  const QPointF d = px - m.centre();
  for (int k = 0; k < 4; ++k) {
    const double phi = k * std::numbers::pi / 4;
    if (std::abs(-std::sin(phi) * d.x() - std::cos(phi) * d.y()) < 3) return false;
  }
  for (const QPointF& q : markers)
    if (QLineF(q, px).length() < 14) return false;
  // The angle labels inside the rim at phi = 0 and phi = 90 degrees.
  for (const QPointF& label : {m.pixelFromDisc({1.0, 0.0}), m.pixelFromDisc({0.0, 1.0})})
    if (QLineF(label, px).length() < 48) return false;
  return true;
}

}  // namespace

class ViewsTest : public QObject {
  Q_OBJECT

  std::unique_ptr<MainWindow> window_;
  StudioDocument* doc_ = nullptr;
  Project truth_;  // the parameters the views must show, as set
  int texel_ = 0;

 private slots:
  void initTestCase() {
    test::isolateSettings("ViewsTest");
    window_ = std::make_unique<MainWindow>();
    window_->setAutosaveInterval(0);
    window_->resize(1500, 950);
    window_->show();
    QVERIFY(QTest::qWaitForWindowExposed(window_.get()));
    QVERIFY2(window_->openPath("@default"), qPrintable(window_->lastError()));
    // The slice views large enough to check many pixels of each disc.
    window_->panel("slices")->setFloating(true);
    window_->panel("slices")->resize(900, 860);
    // The lobe editor's centres are drawn over the fitted discs; the pixels
    // checked here are the views' own, so its overlay is taken off.
    for (HemisphereRole role : {HemisphereRole::Light, HemisphereRole::View})
      window_->sliceView()->hemisphere(role, Content::Fitted)->setOverlay(nullptr);
    doc_ = window_->document();
    QCOMPARE(doc_->inputSpec(), QString("@default"));
    truth_ = test::randomProject(*doc_, 7);
    doc_->setProject(truth_);
    texel_ = 7 * doc_->width() + 5;
    doc_->setPickedTexel(texel_);
    doc_->setPair(20, 14);
    doc_->setExposure(1.5);
    doc_->setDifferenceGain(8);
    QCoreApplication::processEvents();
  }

  void cleanupTestCase() {
    window_->setSavePrompt([] { return QMessageBox::Discard; });
    window_.reset();
  }

  // Every measured direction of both hemispheres, raw, fitted and difference:
  // the value the view reports, and the colour it draws there (points mode).
  void sliceViewsShowCoreValues() {
    const Sampling& S = doc_->sampling();
    const ParameterLayout L = truth_.settings.layout();
    const double* x = truth_.params.data() + std::size_t(texel_) * L.size();
    const ToneMap tone{doc_->exposure(), doc_->gamma()};
    for (HemisphereRole role : {HemisphereRole::Light, HemisphereRole::View}) {
      for (Content content : {Content::Raw, Content::Fitted, Content::Difference}) {
        HemisphereView* view = window_->sliceView()->hemisphere(role, content);
        QVERIFY(view->hasData());
        const QImage drawn = view->rendered();
        const HemisphereMapping m = view->mapping();
        const int count = role == HemisphereRole::Light ? S.lightCount() : S.viewCount();
        int checkedPixels = 0;
        for (int i = 0; i < count; ++i) {
          const int l = role == HemisphereRole::Light ? i : doc_->lightIndex();
          const int v = role == HemisphereRole::View ? i : doc_->viewIndex();
          const int k = S.pairIndex(l, v);
          const Eigen::Vector3d raw = storeValue(doc_->store(), texel_, k);
          const Eigen::Vector3d fit = model::evaluate(L, x, S.lights()[l].w, S.views()[v].w);
          const Eigen::Vector3d expected = content == Content::Raw ? raw
                                           : content == Content::Fitted
                                               ? fit
                                               : (raw - fit).cwiseAbs() * 8.0;
          const Eigen::Vector3d shown = view->sampleValue(i);
          QVERIFY2((shown - expected).norm() <= 1e-9 * (1.0 + expected.norm()),
                   qPrintable(QString("direction %1: shown %2, core %3")
                                  .arg(i)
                                  .arg(shown[0])
                                  .arg(expected[0])));
          if (content == Content::Fitted) continue;  // drawn continuously: checked below
          // The point's centre pixel, unless a marker covers it.
          const QPointF c =
              m.toPixel(role == HemisphereRole::Light ? S.lights()[l].w : S.views()[v].w);
          const QPointF chosen = m.toPixel(
              view->directions()[std::size_t(role == HemisphereRole::Light ? doc_->lightIndex()
                                                                           : doc_->viewIndex())]
                  .w);
          const Eigen::Vector3d f = view->fixedDirection().w;
          if (QLineF(c, chosen).length() < 12 || QLineF(c, m.toPixel(f)).length() < 12 ||
              QLineF(c, m.toPixel(Eigen::Vector3d(-f.x(), -f.y(), f.z()))).length() < 12)
            continue;
          const QRgb got = drawn.pixel(int(std::floor(c.x())), int(std::floor(c.y())));
          QVERIFY2(sameColour(got, tone.rgb(expected), 2),
                   qPrintable(QString("direction %1 drawn %2, expected %3")
                                  .arg(i)
                                  .arg(describe(got))
                                  .arg(describe(tone.rgb(expected)))));
          ++checkedPixels;
        }
        if (content != Content::Fitted) QVERIFY(checkedPixels > count / 2);
      }
    }
  }

  // The fitted discs are rho^ evaluated at each pixel's direction.
  void fittedDiscIsModelEvaluate() {
    const ParameterLayout L = truth_.settings.layout();
    const double* x = truth_.params.data() + std::size_t(texel_) * L.size();
    const ToneMap tone{doc_->exposure(), doc_->gamma()};
    const Sampling& S = doc_->sampling();
    for (HemisphereRole role : {HemisphereRole::Light, HemisphereRole::View}) {
      HemisphereView* view = window_->sliceView()->hemisphere(role, Content::Fitted);
      const QImage drawn = view->rendered();
      const HemisphereMapping m = view->mapping();
      const Eigen::Vector3d fixed = view->fixedDirection().w;
      const std::vector<QPointF> markers = {
          m.toPixel(
              view->directions()[std::size_t(role == HemisphereRole::Light ? doc_->lightIndex()
                                                                           : doc_->viewIndex())]
                  .w),
          m.toPixel(fixed), m.toPixel(Eigen::Vector3d(-fixed.x(), -fixed.y(), fixed.z()))};
      int checked = 0, distinct = 0;
      QRgb first = 0;
      for (int y = 0; y < drawn.height(); y += 3)
        for (int xpx = 0; xpx < drawn.width(); xpx += 3) {
          const QPointF centre(xpx + 0.5, y + 0.5);
          if (!clearOfOverlays(m, centre, markers)) continue;
          const Eigen::Vector3d w = m.toDirection(centre);
          const Eigen::Vector3d expected = role == HemisphereRole::Light
                                               ? model::evaluate(L, x, w, fixed)
                                               : model::evaluate(L, x, fixed, w);
          QVERIFY((view->valueAt(w) - expected).norm() <= 1e-12 * (1 + expected.norm()));
          const QRgb got = drawn.pixel(xpx, y);
          QVERIFY2(sameColour(got, tone.rgb(expected)),
                   qPrintable(QString("pixel (%1, %2): drawn %3, expected %4")
                                  .arg(xpx)
                                  .arg(y)
                                  .arg(describe(got))
                                  .arg(describe(tone.rgb(expected)))));
          if (checked++ == 0) first = got;
          if (got != first) ++distinct;
        }
      QVERIFY(checked > 500);
      QVERIFY(distinct > 0);  // not a flat disc
      (void)S;
    }
  }

  // Voronoi cells: a pixel shows the value of its nearest measured direction.
  void voronoiCellsShowNearestSample() {
    window_->sliceView()->setVoronoi(true);
    HemisphereView* view = window_->sliceView()->hemisphere(HemisphereRole::View, Content::Raw);
    QVERIFY(view->voronoi());
    const QImage drawn = view->rendered();
    const HemisphereMapping m = view->mapping();
    const ToneMap tone{doc_->exposure(), doc_->gamma()};
    const Sampling& S = doc_->sampling();
    const Eigen::Vector3d f = view->fixedDirection().w;
    const std::vector<QPointF> markers = {m.toPixel(S.views()[std::size_t(doc_->viewIndex())].w),
                                          m.toPixel(f),
                                          m.toPixel(Eigen::Vector3d(-f.x(), -f.y(), f.z()))};
    int checked = 0;
    for (int y = 0; y < drawn.height(); y += 4)
      for (int x = 0; x < drawn.width(); x += 4) {
        const QPointF centre(x + 0.5, y + 0.5);
        if (!clearOfOverlays(m, centre, markers)) continue;
        const Eigen::Vector3d w = m.toDirection(centre);
        int nearest = 0;  // largest cosine, computed here
        for (int v = 1; v < S.viewCount(); ++v)
          if (S.views()[v].w.dot(w) > S.views()[nearest].w.dot(w)) nearest = v;
        const Eigen::Vector3d expected =
            storeValue(doc_->store(), texel_, S.pairIndex(doc_->lightIndex(), nearest));
        QVERIFY2(sameColour(drawn.pixel(x, y), tone.rgb(expected)),
                 qPrintable(QString("pixel (%1, %2)").arg(x).arg(y)));
        ++checked;
      }
    QVERIFY(checked > 300);
    window_->sliceView()->setVoronoi(false);
  }

  // Eq. (21) restricted to the texel, from model::objective (Eq. (10)).
  void seRatioLabelIsCores() {
    const ParameterLayout L = truth_.settings.layout();
    const double* x = truth_.params.data() + std::size_t(texel_) * L.size();
    const Sampling& S = doc_->sampling();
    std::vector<float> rho(doc_->store().stride());
    doc_->store().abrdf(texel_, rho.data());
    const double E = model::objective(L, x, S, rho.data(), nullptr);
    double energy = 0;
    for (int k = 0; k < S.pairCount(); ++k)
      for (int c = 0; c < 3; ++c)
        energy += S.weight(k) * double(rho[std::size_t(k) * 3 + c]) * rho[std::size_t(k) * 3 + c];
    const double percent = 100.0 * E / energy;
    QVERIFY(percent > 0.0);
    QCOMPARE(window_->sliceView()->seRatioLabel()->text(),
             QString("SE ratio %1 %").arg(percent, 0, 'f', 3));
    QVERIFY(std::abs(doc_->texelSeRatioPercent(texel_) - percent) <= 1e-6 * percent);
  }

  // The great circle passes through the chosen light and view; its dots are
  // the store's values, its curve model::evaluate along the circle.
  void greatCirclePlot() {
    GreatCirclePlot* plot = window_->sliceView()->plot();
    const Sampling& S = doc_->sampling();
    const ParameterLayout L = truth_.settings.layout();
    const double* x = truth_.params.data() + std::size_t(texel_) * L.size();
    for (HemisphereRole role : {HemisphereRole::Light, HemisphereRole::View}) {
      plot->setRole(role);
      Eigen::Vector3d a, b;
      plot->circle(a, b);
      const Eigen::Vector3d n = a.cross(b);
      QVERIFY(std::abs(n.norm() - 1.0) < 1e-9);
      QVERIFY(std::abs(S.lights()[std::size_t(doc_->lightIndex())].w.dot(n)) < 1e-9);
      QVERIFY(std::abs(S.views()[std::size_t(doc_->viewIndex())].w.dot(n)) < 1e-9);
      const auto samples = plot->measuredSamples();
      QVERIFY(samples.size() >= 3);
      for (const auto& s : samples) {
        const int k = role == HemisphereRole::Light ? S.pairIndex(s.index, doc_->viewIndex())
                                                    : S.pairIndex(doc_->lightIndex(), s.index);
        QVERIFY((s.rho - storeValue(doc_->store(), texel_, k)).norm() == 0.0);
        const Eigen::Vector3d& w =
            role == HemisphereRole::Light ? S.lights()[s.index].w : S.views()[s.index].w;
        QVERIFY(std::abs(w.dot(n)) <=
                std::sin(GreatCirclePlot::kToleranceDeg * std::numbers::pi / 180) + 1e-12);
      }
      for (double t : {0.0, 33.0, 90.0, 151.0}) {
        const Eigen::Vector3d w = plot->pointAt(t);
        QVERIFY(w.z() >= -1e-12);
        const Eigen::Vector3d expected =
            role == HemisphereRole::Light
                ? model::evaluate(L, x, w, S.views()[std::size_t(doc_->viewIndex())].w)
                : model::evaluate(L, x, S.lights()[std::size_t(doc_->lightIndex())].w, w);
        QVERIFY((plot->fittedAt(t) - expected).norm() <= 1e-12 * (1 + expected.norm()));
      }
    }
    plot->setRole(HemisphereRole::Light);
  }

  // The BTF view's image: every texel of the pair, in each mode.
  void btfViewShowsThePair() {
    BtfView* view = window_->btfView();
    const Sampling& S = doc_->sampling();
    const int k = S.pairIndex(doc_->lightIndex(), doc_->viewIndex());
    const ParameterLayout L = truth_.settings.layout();
    const ToneMap tone{doc_->exposure(), doc_->gamma()};
    for (DisplayMode mode : {DisplayMode::Raw, DisplayMode::Fitted, DisplayMode::Difference}) {
      doc_->setDisplayMode(mode);
      const QImage image = view->image();
      QCOMPARE(image.size(), QSize(doc_->width(), doc_->height()));
      for (int y = 0; y < doc_->height(); ++y)
        for (int x = 0; x < doc_->width(); ++x) {
          const int t = y * doc_->width() + x;
          const Eigen::Vector3d raw = storeValue(doc_->store(), t, k);
          const Eigen::Vector3d fit = model::evaluate(
              L, truth_.params.data() + std::size_t(t) * L.size(), S.light(k).w, S.view(k).w);
          const Eigen::Vector3d expected = mode == DisplayMode::Raw ? raw
                                           : mode == DisplayMode::Fitted
                                               ? fit
                                               : (raw - fit).cwiseAbs() * 8.0;
          QVERIFY((view->shownValue(x, y) - expected).norm() <= 1e-6 * (1 + expected.norm()));
          QVERIFY2(sameColour(image.pixel(x, y), tone.rgb(expected)),
                   qPrintable(QString("texel (%1, %2) mode %3").arg(x).arg(y).arg(int(mode))));
        }
    }
    doc_->setDisplayMode(DisplayMode::Raw);
    // Exposure changes what is drawn: one stop brighter is 2^(1/gamma) brighter.
    const QRgb before = view->image().pixel(3, 3);
    doc_->setExposure(doc_->exposure() + 1.0);
    const QRgb after = view->image().pixel(3, 3);
    QVERIFY(qRed(after) > qRed(before) || qRed(after) == 255);
    doc_->setExposure(doc_->exposure() - 1.0);
  }

  // A click picks the texel under the cursor; a drag selects whole texels.
  void clickPicksDragSelects() {
    BtfView* view = window_->btfView();
    QWidget* canvas = view->canvas();
    const QPointF p = view->canvasFromTexel(QPointF(9.5, 4.5));
    QTest::mouseClick(canvas, Qt::LeftButton, {}, p.toPoint());
    QCOMPARE(doc_->pickedTexel(), 4 * doc_->width() + 9);
    const QPointF a = view->canvasFromTexel(QPointF(2.5, 3.5)),
                  b = view->canvasFromTexel(QPointF(6.5, 8.5));
    sendMouse(canvas, QEvent::MouseButtonPress, Qt::LeftButton, Qt::LeftButton, a);
    sendMouse(canvas, QEvent::MouseMove, Qt::NoButton, Qt::LeftButton, (a + b) / 2);
    sendMouse(canvas, QEvent::MouseMove, Qt::NoButton, Qt::LeftButton, b);
    sendMouse(canvas, QEvent::MouseButtonRelease, Qt::LeftButton, Qt::NoButton, b);
    QCOMPARE(doc_->selection(), QRect(2, 3, 5, 6));
    QCOMPARE(doc_->editTargets().size(), 30);
    QCOMPARE(doc_->pickedTexel(), 4 * doc_->width() + 9);  // a drag does not pick
    // Zoom about the cursor keeps the texel under it.
    const QPointF anchor = view->canvasFromTexel(QPointF(10.25, 12.75));
    view->setZoom(view->zoom() * 2.0, anchor);
    const QPointF t = view->texelFromCanvas(anchor);
    QVERIFY(std::abs(t.x() - 10.25) < 1e-9 && std::abs(t.y() - 12.75) < 1e-9);
    QTest::mouseClick(canvas, Qt::LeftButton, {},
                      view->canvasFromTexel(QPointF(5.5, 7.5)).toPoint());
    QCOMPARE(doc_->pickedTexel(), texel_);
    QVERIFY(doc_->selection().isEmpty());
  }

  // The pickers and the hemisphere discs choose the nearest measured direction.
  void pickersChooseDirections() {
    const Sampling& S = doc_->sampling();
    DirectionPicker* lights = window_->btfView()->lightPicker();
    QTest::mouseClick(lights, Qt::LeftButton, {},
                      lights->mapping().toPixel(S.lights()[33].w).toPoint());
    QCOMPARE(doc_->lightIndex(), 33);
    DirectionPicker* views = window_->btfView()->viewPicker();
    QTest::mouseClick(views, Qt::LeftButton, {},
                      views->mapping().toPixel(S.views()[61].w).toPoint());
    QCOMPARE(doc_->viewIndex(), 61);
    HemisphereView* disc = window_->sliceView()->hemisphere(HemisphereRole::Light, Content::Raw);
    QTest::mouseClick(disc, Qt::LeftButton, {},
                      disc->mapping().toPixel(S.lights()[47].w).toPoint());
    QCOMPARE(doc_->lightIndex(), 47);
    QCOMPARE(doc_->viewIndex(), 61);
    doc_->setPair(20, 14);
  }

  // The overlay hook: drawn on top with the view's mapping, and it gets the mouse first.
  void overlayHook() {
    struct Probe : HemisphereOverlay {
      int paints = 0, presses = 0;
      QPointF lastDisc;
      void paint(QPainter& p, const HemisphereMapping& m) override {
        ++paints;
        p.fillRect(QRectF(m.toPixel(Eigen::Vector3d::UnitZ()) - QPointF(3, 3), QSizeF(6, 6)),
                   Qt::magenta);
      }
      bool mousePress(QMouseEvent* e, const HemisphereMapping& m) override {
        ++presses;
        lastDisc = m.discFromPixel(e->position());
        return true;
      }
    } probe;
    HemisphereView* disc = window_->sliceView()->hemisphere(HemisphereRole::View, Content::Fitted);
    disc->setOverlay(&probe);
    const QImage drawn = disc->rendered();
    QVERIFY(probe.paints >= 1);
    const QPointF pole = disc->mapping().toPixel(Eigen::Vector3d::UnitZ());
    QCOMPARE(drawn.pixel(pole.toPoint()), QColor(Qt::magenta).rgb());
    const int view = doc_->viewIndex();
    QTest::mouseClick(disc, Qt::LeftButton, {},
                      disc->mapping().toPixel(doc_->sampling().views()[5].w).toPoint());
    QCOMPARE(probe.presses, 1);
    QCOMPARE(doc_->viewIndex(), view);  // consumed: no pick
    disc->setOverlay(nullptr);
    // The mapping: theta-linear, phi from +u, +v up the screen.
    const Eigen::Vector3d w = Direction::fromDegrees(45, 90).w;
    const QPointF uv = HemisphereMapping::discFromDirection(w);
    QVERIFY(std::abs(uv.x()) < 1e-12 && std::abs(uv.y() - 0.5) < 1e-12);
    QVERIFY((HemisphereMapping::directionFromDisc(uv) - w).norm() < 1e-12);
  }
};

QTEST_MAIN(ViewsTest)
#include "ViewsTest.moc"

// The BTF view's Error mode and the pair's metrics: the false colour of every
// texel is the ramp at its error over the colour bar's top (the pair's largest
// error), the bar is drawn with its labels, and RMSE, the relative SE and the
// max |rho - rho^| of the pair agree with sums over the document's raw and
// fitted ABRDFs (core's evaluation).

#include <QComboBox>
#include <QLabel>
#include <QtTest>
#include <cmath>

#include "FitTestUtil.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/views/BtfView.h"
#include "lobe/ui/views/FalseColour.h"

using namespace lobe;
using namespace lobe::ui;

class ErrorViewTest : public QObject {
  Q_OBJECT

 private slots:
  void falseColourAndMetrics();
};

void ErrorViewTest::falseColourAndMetrics() {
  StudioDocument doc;
  doc.openInput("@default:4");
  doc.setProject(test::handMadeProject(doc, 2, 2));
  BtfView view(&doc);
  view.resize(900, 600);
  view.show();
  QVERIFY(QTest::qWaitForWindowExposed(&view));
  doc.setPair(2, 5);
  const int k = doc.sampling().pairIndex(2, 5);
  const int W = doc.width(), T = W * doc.height();

  // The reference: the pair's raw and fitted values (fitted as the view keeps them, in float).
  std::vector<double> absolute(static_cast<std::size_t>(T)), rawRms(static_cast<std::size_t>(T));
  double d2 = 0, r2 = 0, maxAbs = 0;
  for (int t = 0; t < T; ++t) {
    const std::vector<float> raw = doc.rawAbrdf(t), fit = doc.fittedAbrdf(t);
    double e = 0, r = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = double(raw[std::size_t(3 * k + c)]) - double(fit[std::size_t(3 * k + c)]);
      e += d * d;
      r += double(raw[std::size_t(3 * k + c)]) * raw[std::size_t(3 * k + c)];
      maxAbs = std::max(maxAbs, std::abs(d));
    }
    d2 += e;
    r2 += r;
    absolute[std::size_t(t)] = std::sqrt(e / 3);
    rawRms[std::size_t(t)] = std::sqrt(r / 3);
  }
  const BtfView::PairMetrics m = view.pairMetrics();
  QVERIFY(std::abs(m.rmse - std::sqrt(d2 / (3.0 * T))) <= 1e-12 * m.rmse);
  QVERIFY(std::abs(m.relativeSePercent - 100.0 * d2 / r2) <= 1e-12 * m.relativeSePercent);
  QCOMPARE(m.maxAbs, maxAbs);
  QVERIFY(m.rmse > 0);
  auto* label = view.findChild<QLabel*>("pairMetrics");
  QVERIFY(label->text().contains(QString::number(m.rmse, 'g', 4)));
  QVERIFY(label->text().contains(QString::number(m.relativeSePercent, 'f', 3) + " %"));

  doc.setDisplayMode(DisplayMode::Error);
  const double top = *std::max_element(absolute.begin(), absolute.end());
  QCOMPARE(view.errorScale(), top);
  for (int t = 0; t < T; ++t) {
    QVERIFY(std::abs(view.errorAt(t % W, t / W) - absolute[std::size_t(t)]) <= 1e-12 * top);
    QCOMPARE(view.image().pixel(t % W, t / W), falseColour(absolute[std::size_t(t)] / top).rgb());
  }
  QVERIFY(view.image().pixel(0, 0) != view.image().pixel(1, 0) ||
          view.image().pixel(0, 0) != view.image().pixel(2, 1));

  // The colour bar on the canvas: yellow at its top, dark blue at its bottom.
  const QImage canvas = view.canvas()->grab().toImage();
  const QRect bar = view.colourBarRect();
  QVERIFY(canvas.rect().contains(bar));
  const QColor high = canvas.pixelColor(bar.center().x(), bar.top() + 3);
  const QColor low = canvas.pixelColor(bar.center().x(), bar.bottom() - 3);
  QVERIFY2(high.red() > 200 && high.green() > 200 && high.blue() < 100, qPrintable(high.name()));
  QVERIFY2(low.red() < 100 && low.green() < 60 && low.blue() > 60, qPrintable(low.name()));

  // Relative: the RMS error over the RMS of rho (floored at 1e-3 of the largest), in percent.
  view.findChild<QComboBox*>("errorMeasure")->setCurrentIndex(1);
  QCOMPARE(view.errorMeasure(), BtfView::ErrorMeasure::Relative);
  QVERIFY(view.errorUnit().contains("%"));
  const double floor = 1e-3 * *std::max_element(rawRms.begin(), rawRms.end());
  for (int t = 0; t < T; ++t) {
    const double want = 100.0 * absolute[std::size_t(t)] / std::max(rawRms[std::size_t(t)], floor);
    QVERIFY(std::abs(view.errorAt(t % W, t / W) - want) <= 1e-9 * want);
  }
  // The mode is kept with the view.
  QCOMPARE(doc.viewState()["mode"].get<std::string>(), std::string("error"));
}

QTEST_MAIN(ErrorViewTest)
#include "ErrorViewTest.moc"

// The lobe editor's tools: the colour picker on a swatch (the real
// QColorDialog, an undoable edit that keeps the lobe's intensity), the polar
// plot of a lobe's cross-section (Eq. (1) along the great circle through each
// centre) and the texel's SE ratio, with the edit's change, updated at every
// step of a slider drag.

#include <QColorDialog>
#include <QLabel>
#include <QSlider>
#include <QTableWidget>
#include <QTimer>
#include <QUndoStack>
#include <QtTest>
#include <cmath>
#include <functional>

#include "FitTestUtil.h"
#include "edit/LobeCrossSection.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/views/HemisphereOverlay.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

constexpr int kJ = 2, kNp = 2, kTexel = 5;

// Answers the next colour dialog that opens (polling, as it opens inside a
// nested event loop): `answer` runs on it once.
void answerColourDialog(QObject* owner, std::function<void(QColorDialog*)> answer) {
  auto* poll = new QTimer(owner);
  poll->setInterval(20);
  QObject::connect(poll, &QTimer::timeout, owner, [poll, answer] {
    for (QWidget* w : QApplication::topLevelWidgets())
      if (auto* d = qobject_cast<QColorDialog*>(w); d && d->isVisible()) {
        poll->stop();
        poll->deleteLater();
        answer(d);
        return;
      }
  });
  poll->start();
}

// Every centre xi(j, n) at the (theta, phi) in degrees that `at(j, n)` gives.
template <class At>
void setCentres(const ParameterLayout& L, double* x, At at) {
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      const auto [thetaDeg, phiDeg] = at(j, n);
      const double theta = thetaDeg * M_PI / 180.0, phi = phiDeg * M_PI / 180.0;
      x[L.xi(j, n)] = std::sin(theta) * std::cos(phi);
      x[L.xi(j, n) + 1] = std::sin(theta) * std::sin(phi);
      x[L.xi(j, n) + 2] = std::cos(theta);
    }
}

// @default:4 with a hand-made project of J lobes and Np variates, `change`
// applied to texel kTexel's parameters, and that texel picked.
void openProject(StudioDocument& doc, int J, int Np,
                 const std::function<void(const ParameterLayout&, double*)>& change = {}) {
  doc.openInput("@default:4");
  Project p = test::handMadeProject(doc, J, Np);
  const ParameterLayout L = p.settings.layout();
  if (change) change(L, p.params.data() + std::size_t(kTexel) * std::size_t(L.size()));
  doc.setProject(std::move(p));
  doc.setPickedTexel(kTexel);
}

}  // namespace

class LobeEditorToolsTest : public QObject {
  Q_OBJECT

 private slots:
  void colourPickerKeepsTheIntensity();
  void crossSectionIsTheVariateFactor();
  void seRatioFollowsASliderDrag();
  void handleLabelsDoNotPileUp();
  void crowdedLabelsAreLeftOutNotPiled();
};

void LobeEditorToolsTest::colourPickerKeepsTheIntensity() {
  StudioDocument doc;
  // An HDR colour: lobe 2's mu above 1.
  openProject(doc, kJ, kNp, [](const ParameterLayout& L, double* x) {
    for (int c = 0; c < 3; ++c) x[L.mu(1, c)] = 2.5 - 0.5 * c;
  });
  const ParameterLayout L = doc.layout();
  LobeEditor editor(&doc);
  editor.resize(700, 800);
  editor.show();
  QVERIFY(QTest::qWaitForWindowExposed(&editor));
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  const std::vector<double> x0 = doc.texelParams(kTexel);
  QCOMPARE(LobeEditor::intensity(x0.data() + L.mu(1, 0), 1.0), 2.5);

  // A double-click on lobe 2's swatch opens the dialog on mu / I; choose orange.
  QColor opened;
  answerColourDialog(this, [&](QColorDialog* d) {
    opened = d->currentColor();
    d->setCurrentColor(QColor(255, 128, 0));
    d->accept();
  });
  const QRect cell = table->visualItemRect(table->item(1, 0));
  QTest::mouseClick(table->viewport(), Qt::LeftButton, {}, cell.center());
  QTest::mouseDClick(table->viewport(), Qt::LeftButton, {}, cell.center());
  QTRY_VERIFY(opened.isValid());
  // Opened on (2.5, 2.0, 1.5) / 2.5, gamma 2.2 encoded.
  QCOMPARE(opened, QColor(255, int(std::round(255 * std::pow(0.8, 1 / 2.2))),
                          int(std::round(255 * std::pow(0.6, 1 / 2.2)))));
  QCOMPARE(doc.undoStack()->count(), 1);
  const std::vector<double> x1 = doc.texelParams(kTexel);
  QCOMPARE(x1[L.mu(1, 0)], 2.5);  // red at 255 keeps the intensity
  QVERIFY(std::abs(x1[L.mu(1, 1)] - 2.5 * std::pow(128 / 255.0, 2.2)) < 1e-12);
  QCOMPARE(x1[L.mu(1, 2)], 0.0);
  // Nothing but lobe 2's colour changed; one undo brings it back.
  std::vector<double> expect = x0;
  for (int c = 0; c < 3; ++c) expect[L.mu(1, c)] = x1[L.mu(1, c)];
  QVERIFY(x1 == expect);
  doc.undoStack()->undo();
  QVERIFY(doc.texelParams(kTexel) == x0);

  // Cancel changes nothing.
  answerColourDialog(this, [](QColorDialog* d) { d->reject(); });
  editor.pickColour(1);
  QCOMPARE(doc.undoStack()->index(), 0);
  QVERIFY(doc.texelParams(kTexel) == x0);
}

void LobeEditorToolsTest::crossSectionIsTheVariateFactor() {
  StudioDocument doc;
  openProject(doc, kJ, kNp);
  LobeEditor editor(&doc);
  auto* plot = editor.findChild<LobeCrossSection*>("crossSection");
  QVERIFY(plot);
  editor.setCurrentLobe(1);
  QCOMPARE(plot->lobe(), 1);
  QCOMPARE(plot->variates(), kNp);
  const ParameterLayout L = doc.layout();
  auto check = [&] {
    const std::vector<double> x = doc.texelParams(kTexel);
    for (int n = 0; n < kNp; ++n) {
      const double* xi = x.data() + L.xi(1, n);
      const Eigen::Vector3d c = Eigen::Vector3d(xi[0], xi[1], xi[2]).normalized();
      const double theta = std::acos(c.z()) * 180.0 / M_PI;
      const double lambda = x[L.lambda(1, n)];
      // The circle passes through the centre at its polar angle, where G = 1.
      QVERIFY((LobeCrossSection::circlePoint(c, theta) - c).norm() < 1e-12);
      QVERIFY(std::abs(plot->value(n, theta) - 1.0) < 1e-12);
      // Eq. (1): G = exp(lambda (cos d - 1)), d the angle from the centre.
      for (double a = -180; a <= 180; a += 15)
        QVERIFY(std::abs(plot->value(n, a) -
                         std::exp(lambda * (std::cos((a - theta) * M_PI / 180.0) - 1.0))) < 1e-12);
    }
  };
  check();
  // An edit of the bandwidth redraws it.
  editor.apply({{LobeEditor::Field{LobeEditor::Field::Lambda, 1, 1, 0}, 30.0}}, "edit");
  check();
  QVERIFY(plot->value(1, 90.0) < 1e-3);
  editor.setCurrentLobe(0);
  QCOMPARE(plot->lobe(), 0);
}

void LobeEditorToolsTest::seRatioFollowsASliderDrag() {
  StudioDocument doc;
  openProject(doc, kJ, kNp);
  LobeEditor editor(&doc);
  editor.resize(700, 800);
  editor.show();
  QVERIFY(QTest::qWaitForWindowExposed(&editor));
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  auto* slider = editor.findChild<QSlider*>("paramSlider");
  auto* se = editor.findChild<QLabel*>("seLabel");
  table->setCurrentCell(0, 4 + 2);  // lambda_{1,1}
  const double before = doc.texelSeRatioPercent(kTexel);
  QCOMPARE(se->text(), QString("%1 %").arg(before, 0, 'f', 4));

  // Every step of the drag shows the SE ratio of the parameters it set, and
  // the change from before the drag, not from the step before.
  QPoint p = test::sliderHandleCentre(slider);
  QTest::mousePress(slider, Qt::LeftButton, {}, p);
  QStringList shown;
  for (int i = 0; i < 5; ++i) {
    p += QPoint(15, 0);
    QTest::mouseMove(slider, p);
    const double now = doc.texelSeRatioPercent(kTexel);
    const QString want = QString("%1 %   (%2%3 from %4 % before the edit)")
                             .arg(now, 0, 'f', 4)
                             .arg(now >= before ? "+" : "\u2212")
                             .arg(std::abs(now - before), 0, 'f', 4)
                             .arg(before, 0, 'f', 4);
    QCOMPARE(se->text(), want);
    shown << se->text();
  }
  QTest::mouseRelease(slider, Qt::LeftButton, {}, p);
  shown.removeDuplicates();
  QVERIFY2(shown.size() >= 3, qPrintable(shown.join(" | ")));
  QCOMPARE(doc.undoStack()->count(), 1);
  // Another texel shows its plain SE ratio.
  doc.setPickedTexel(kTexel + 1);
  QCOMPARE(se->text(), QString("%1 %").arg(doc.texelSeRatioPercent(kTexel + 1), 0, 'f', 4));
}

void LobeEditorToolsTest::handleLabelsDoNotPileUp() {
  StudioDocument doc;
  // All but one of the twelve centres within 3 degrees of (theta 35, phi 40),
  // the last near the rim (theta 85).
  openProject(doc, 4, 3, [](const ParameterLayout& L, double* x) {
    setCentres(L, x, [](int j, int n) {
      return std::pair{(j == 3 && n == 2) ? 85.0 : 35.0 + 0.5 * j, 40.0 + 0.7 * n};
    });
  });
  LobeEditor editor(&doc);
  editor.setCurrentLobe(2);
  const HemisphereMapping m(QRectF(0, 0, 220, 220), HemisphereRole::Light);
  const QVector<LobeEditor::HandleLabel> labels = editor.handleLabels(m);
  QCOMPARE(labels.size(), 12);
  QCOMPARE(labels.front().j, 2);  // the current lobe's come first
  int detached = 0;
  for (qsizetype a = 0; a < labels.size(); ++a) {
    const QRectF box = labels[a].box;
    QVERIFY(box.width() > 10 && box.height() > 8);
    // On the disc (and the overlay's 8 px margin).
    for (const QPointF& c : {box.topLeft(), box.topRight(), box.bottomLeft(), box.bottomRight()})
      QVERIFY(std::hypot(c.x() - m.centre().x(), c.y() - m.centre().y()) <=
              m.radiusPx() + 8.0 + 1e-9);
    // No two labels overlap, and no label covers a handle.
    for (qsizetype b = 0; b < labels.size(); ++b) {
      if (b != a)
        QVERIFY2(box.intersected(labels[b].box).isEmpty(),
                 qPrintable(labels[a].text + " over " + labels[b].text));
      const QPointF h = labels[b].anchor;
      QVERIFY2(!box.intersects(QRectF(h.x() - 6, h.y() - 6, 12, 12)),
               qPrintable(labels[a].text + " over handle " + labels[b].text));
    }
    // Near its handle.
    QVERIFY(std::hypot(box.center().x() - labels[a].anchor.x(),
                       box.center().y() - labels[a].anchor.y()) < 110.0);
    detached += labels[a].detached;
  }
  QVERIFY(detached > 0);  // the pile needs leader lines
}

// The slice view's small discs: J = 8, Np = 3 (24 handles) in a band of the
// upper hemisphere on a 135 px disc, too many for every label. The labels
// shown still never overlap each other or a shown label's handle, and the
// current lobe keeps all of its labels.
void LobeEditorToolsTest::crowdedLabelsAreLeftOutNotPiled() {
  StudioDocument doc;
  openProject(doc, 8, 3, [](const ParameterLayout& L, double* x) {
    setCentres(L, x, [](int j, int n) {
      return std::pair{20.0 + 6.0 * n + 1.5 * j, 30.0 * j + 9.0 * n};
    });
  });
  LobeEditor editor(&doc);
  editor.setCurrentLobe(5);
  const HemisphereMapping m(QRectF(0, 0, 135, 135), HemisphereRole::Light);
  const QVector<LobeEditor::HandleLabel> labels = editor.handleLabels(m);
  QVERIFY2(labels.size() < 24, "all 24 labels fit: the case is not crowded");
  int current = 0;
  for (const auto& l : labels) current += l.j == 5;
  QCOMPARE(current, 3);
  for (qsizetype a = 0; a < labels.size(); ++a) {
    for (qsizetype b = 0; b < labels.size(); ++b) {
      if (b != a)
        QVERIFY2(labels[a].box.intersected(labels[b].box).isEmpty(),
                 qPrintable(labels[a].text + " over " + labels[b].text));
      const QPointF h = labels[b].anchor;
      QVERIFY2(!labels[a].box.intersects(QRectF(h.x() - 6, h.y() - 6, 12, 12)),
               qPrintable(labels[a].text + " over handle " + labels[b].text));
    }
  }
}

QTEST_MAIN(LobeEditorToolsTest)
#include "LobeEditorToolsTest.moc"

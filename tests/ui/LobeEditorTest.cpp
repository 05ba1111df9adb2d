// The lobe editor driven through its widgets: a bandwidth typed into a cell
// changes the reconstruction (Eq. 8) exactly as an independent evaluation of
// the edited parameters says, undo and redo restore it bit for bit, a slider
// drag is one undo step, selections take the same values or the same delta,
// and the hemisphere overlay drags centres and wheels bandwidths.

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QSignalSpy>
#include <QSlider>
#include <QStyleOptionSlider>
#include <QTableWidget>
#include <QUndoStack>
#include <QtTest>
#include <cmath>

#include "FitTestUtil.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/views/HemisphereOverlay.h"
#include "lobe/ui/views/HemisphereView.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

constexpr int kJ = 2, kNp = 2;
// Lobe table columns: swatch, R, G, B, then (theta, phi, lambda) per variate.
int lambdaColumn(int n) {
  return 4 + 3 * n + 2;
}

struct Fixture {
  StudioDocument doc;
  Fixture() {
    doc.openInput("@default:4");
    doc.setProject(test::handMadeProject(doc, kJ, kNp));
    doc.setPickedTexel(5);
  }
};

}  // namespace

class LobeEditorTest : public QObject {
  Q_OBJECT

 private slots:
  void tableShowsTheTexel();
  void bandwidthCellEditUndoRedo();
  void sliderDragIsOneUndoStep();
  void selectionSameValuesAndSameDelta();
  void overlayDragsCentresAndWheelsBandwidths();
  void overlayOnAHemisphereView();
  void saysWhetherTheFitIsEditable();
};

void LobeEditorTest::tableShowsTheTexel() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.show();
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  QVERIFY(table);
  QCOMPARE(table->rowCount(), kJ);
  QCOMPARE(table->columnCount(), 4 + 3 * kNp);
  const ParameterLayout L = f.doc.layout();
  const std::vector<double> x = f.doc.texelParams(5);
  for (int j = 0; j < kJ; ++j) {
    QCOMPARE(table->item(j, 1)->data(Qt::EditRole).toDouble(), x[L.mu(j, 0)]);
    for (int n = 0; n < kNp; ++n) {
      QCOMPARE(table->item(j, lambdaColumn(n))->data(Qt::EditRole).toDouble(), x[L.lambda(j, n)]);
      // theta from the stored centre, independently of the editor's code.
      const double* xi = x.data() + L.xi(j, n);
      const double theta =
          std::acos(xi[2] / std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]));
      QVERIFY(std::abs(table->item(j, 4 + 3 * n)->data(Qt::EditRole).toDouble() -
                       theta * 180.0 / M_PI) < 1e-9);
    }
  }
  auto* se = editor.findChild<QLabel*>("seLabel");
  QVERIFY(se->text().startsWith(QString::number(f.doc.texelSeRatioPercent(5), 'f', 4)));
}

void LobeEditorTest::bandwidthCellEditUndoRedo() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.show();
  QVERIFY(QTest::qWaitForWindowExposed(&editor));
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  auto* se = editor.findChild<QLabel*>("seLabel");
  const ParameterLayout L = f.doc.layout();
  const std::vector<double> x0 = f.doc.texelParams(5);
  const std::vector<float> rho0 = f.doc.fittedAbrdf(5);
  const QString se0 = se->text();

  // Type 12.5 into lobe 2's first bandwidth through the cell's spin box.
  QTableWidgetItem* item = table->item(1, lambdaColumn(0));
  table->setCurrentItem(item);
  table->editItem(item);
  auto* box = table->findChild<QDoubleSpinBox*>("cellEditor");
  QVERIFY(box);
  box->selectAll();
  QTest::keyClicks(box, "12.5");
  // The delegate commits Return's value on the next turn of the event loop.
  QTest::keyClick(box, Qt::Key_Return);
  QTRY_COMPARE(f.doc.undoStack()->count(), 1);

  std::vector<double> x1 = x0;
  x1[L.lambda(1, 0)] = 12.5;
  QVERIFY(f.doc.texelParams(5) == x1);
  const std::vector<float> rho1 = f.doc.fittedAbrdf(5);
  QVERIFY(rho1 != rho0);
  QVERIFY(rho1 == test::reconstruction(f.doc, x1));
  QVERIFY(se->text() != se0);
  QVERIFY(se->text().startsWith(QString::number(f.doc.texelSeRatioPercent(5), 'f', 4)));
  // Only the picked texel changed.
  const std::vector<double> all = test::handMadeProject(f.doc, kJ, kNp).params;
  QVERIFY(f.doc.texelParams(4) ==
          std::vector<double>(all.begin() + 4 * L.size(), all.begin() + 5 * L.size()));

  f.doc.undoStack()->undo();
  QVERIFY(f.doc.texelParams(5) == x0);
  QVERIFY(f.doc.fittedAbrdf(5) == rho0);
  QCOMPARE(table->item(1, lambdaColumn(0))->data(Qt::EditRole).toDouble(), x0[L.lambda(1, 0)]);
  QCOMPARE(se->text(), se0);
  f.doc.undoStack()->redo();
  QVERIFY(f.doc.texelParams(5) == x1);
  QVERIFY(f.doc.fittedAbrdf(5) == rho1);
}

void LobeEditorTest::sliderDragIsOneUndoStep() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.resize(600, 700);
  editor.show();
  QVERIFY(QTest::qWaitForWindowExposed(&editor));
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  auto* slider = editor.findChild<QSlider*>("paramSlider");
  const ParameterLayout L = f.doc.layout();
  table->setCurrentCell(0, lambdaColumn(1));  // the slider follows lambda_{1,2}
  QVERIFY(slider->isEnabled());
  const std::vector<double> x0 = f.doc.texelParams(5);
  const std::vector<float> rho0 = f.doc.fittedAbrdf(5);
  QSignalSpy changed(&f.doc, &StudioDocument::parametersChanged);

  // A real mouse drag: press on the handle, move in steps, release.
  QPoint p = test::sliderHandleCentre(slider);
  QTest::mousePress(slider, Qt::LeftButton, {}, p);
  for (int i = 0; i < 6; ++i) {
    p += QPoint(12, 0);
    QTest::mouseMove(slider, p);
  }
  QTest::mouseRelease(slider, Qt::LeftButton, {}, p);
  QVERIFY2(changed.count() >= 3, qPrintable(QString("%1 live updates").arg(changed.count())));
  QCOMPARE(f.doc.undoStack()->count(), 1);
  const std::vector<double> x1 = f.doc.texelParams(5);
  QVERIFY(x1[L.lambda(0, 1)] > x0[L.lambda(0, 1)]);
  // Nothing but that bandwidth moved.
  std::vector<double> expect = x0;
  expect[L.lambda(0, 1)] = x1[L.lambda(0, 1)];
  QVERIFY(x1 == expect);
  QVERIFY(f.doc.fittedAbrdf(5) == test::reconstruction(f.doc, x1));

  // A second drag is a second step; undoing both returns to the start exactly.
  p = test::sliderHandleCentre(slider);
  QTest::mousePress(slider, Qt::LeftButton, {}, p);
  for (int i = 0; i < 3; ++i) {
    p -= QPoint(10, 0);
    QTest::mouseMove(slider, p);
  }
  QTest::mouseRelease(slider, Qt::LeftButton, {}, p);
  QCOMPARE(f.doc.undoStack()->count(), 2);
  f.doc.undoStack()->undo();
  QVERIFY(f.doc.texelParams(5) == x1);
  f.doc.undoStack()->undo();
  QVERIFY(f.doc.texelParams(5) == x0);
  QVERIFY(f.doc.fittedAbrdf(5) == rho0);
}

void LobeEditorTest::selectionSameValuesAndSameDelta() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.show();
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  auto* mode = editor.findChild<QComboBox*>("applyMode");
  const ParameterLayout L = f.doc.layout();
  f.doc.setSelection(QRect(0, 1, 3, 1));  // texels 4, 5, 6; picked 5 is shown
  const QVector<int> targets = f.doc.editTargets();
  QCOMPARE(targets, (QVector<int>{4, 5, 6}));
  // Different starting bandwidths, so the two modes differ.
  f.doc.setTexelParams({4}, [&] {
    auto x = f.doc.texelParams(4);
    x[L.lambda(0, 0)] = 2.0;
    return x;
  }());
  std::vector<std::vector<double>> x0;
  for (int t : targets) x0.push_back(f.doc.texelParams(t));
  const double shown = x0[1][L.lambda(0, 0)];

  mode->setCurrentIndex(1);  // the same change
  table->item(0, lambdaColumn(0))->setData(Qt::EditRole, shown + 1.5);
  for (int i = 0; i < 3; ++i)
    QCOMPARE(f.doc.texelParams(targets[i])[L.lambda(0, 0)], x0[i][L.lambda(0, 0)] + 1.5);
  mode->setCurrentIndex(0);  // the same values
  table->item(0, lambdaColumn(0))->setData(Qt::EditRole, 9.0);
  for (int t : targets) QCOMPARE(f.doc.texelParams(t)[L.lambda(0, 0)], 9.0);
  QCOMPARE(f.doc.undoStack()->count(), 2);
  f.doc.undoStack()->undo();
  f.doc.undoStack()->undo();
  for (int i = 0; i < 3; ++i) QVERIFY(f.doc.texelParams(targets[i]) == x0[i]);
}

void LobeEditorTest::overlayDragsCentresAndWheelsBandwidths() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.show();
  HemisphereOverlay* overlay = editor.overlay();
  QVERIFY(overlay);
  const ParameterLayout L = f.doc.layout();
  const HemisphereMapping m(QRectF(0, 0, 200, 200), HemisphereRole::Light);
  const std::vector<double> x0 = f.doc.texelParams(5);
  const Eigen::Vector3d c(x0[L.xi(1, 0)], x0[L.xi(1, 0) + 1], x0[L.xi(1, 0) + 2]);
  const QPointF from = m.toPixel(c);
  const QPointF to = m.pixelFromDisc({0.3, -0.4});

  QMouseEvent press(QEvent::MouseButtonPress, from, from, Qt::LeftButton, Qt::LeftButton, {});
  QVERIFY(overlay->mousePress(&press, m));
  for (int i = 1; i <= 4; ++i) {
    const QPointF p = from + (to - from) * (i / 4.0);
    QMouseEvent move(QEvent::MouseMove, p, p, Qt::NoButton, Qt::LeftButton, {});
    QVERIFY(overlay->mouseMove(&move, m));
  }
  QMouseEvent release(QEvent::MouseButtonRelease, to, to, Qt::LeftButton, Qt::NoButton, {});
  QVERIFY(overlay->mouseRelease(&release, m));
  QCOMPARE(f.doc.undoStack()->count(), 1);
  const std::vector<double> x1 = f.doc.texelParams(5);
  const Eigen::Vector3d moved =
      Eigen::Vector3d(x1[L.xi(1, 0)], x1[L.xi(1, 0) + 1], x1[L.xi(1, 0) + 2]).normalized();
  QVERIFY((moved - m.toDirection(to)).norm() < 1e-9);

  // Three wheel notches on the moved centre: lambda + 1.5, one undo step.
  for (int i = 0; i < 3; ++i) {
    QWheelEvent wheel(to, to, {}, {0, 120}, Qt::NoButton, {}, Qt::NoScrollPhase, false);
    QVERIFY(overlay->wheel(&wheel, m));
  }
  QCOMPARE(f.doc.undoStack()->count(), 2);
  QVERIFY(std::abs(f.doc.texelParams(5)[L.lambda(1, 0)] - (x0[L.lambda(1, 0)] + 1.5)) < 1e-12);
  // Away from every centre the overlay leaves the mouse to the view.
  const QPointF empty = m.pixelFromDisc({-0.95, 0.0});
  QMouseEvent miss(QEvent::MouseButtonPress, empty, empty, Qt::LeftButton, Qt::LeftButton, {});
  QVERIFY(!overlay->mousePress(&miss, m));
  f.doc.undoStack()->undo();
  f.doc.undoStack()->undo();
  QVERIFY(f.doc.texelParams(5) == x0);
}

// The same through a real HemisphereView: its mouse events reach the overlay
// (installOverlay), and a drag from a centre is one undo step.
void LobeEditorTest::overlayOnAHemisphereView() {
  Fixture f;
  LobeEditor editor(&f.doc);
  HemisphereView view(&f.doc, HemisphereRole::Light, HemisphereView::Content::Fitted);
  editor.installOverlay(&view);
  QCOMPARE(view.overlay(), editor.overlay());
  view.resize(300, 320);
  view.show();
  QVERIFY(QTest::qWaitForWindowExposed(&view));
  const ParameterLayout L = f.doc.layout();
  const std::vector<double> x0 = f.doc.texelParams(5);
  const HemisphereMapping m = view.mapping();
  const Eigen::Vector3d c(x0[L.xi(0, 1)], x0[L.xi(0, 1) + 1], x0[L.xi(0, 1) + 2]);
  const QPoint from = m.toPixel(c).toPoint();
  const QPoint to = m.pixelFromDisc({-0.5, 0.2}).toPoint();
  QTest::mousePress(&view, Qt::LeftButton, {}, from);
  for (int i = 1; i <= 5; ++i) QTest::mouseMove(&view, from + (to - from) * i / 5);
  QTest::mouseRelease(&view, Qt::LeftButton, {}, to);
  QCOMPARE(f.doc.undoStack()->count(), 1);
  const std::vector<double> x1 = f.doc.texelParams(5);
  const Eigen::Vector3d moved =
      Eigen::Vector3d(x1[L.xi(0, 1)], x1[L.xi(0, 1) + 1], x1[L.xi(0, 1) + 2]).normalized();
  QVERIFY((moved - m.toDirection(QPointF(to))).norm() < 1e-9);
  f.doc.undoStack()->undo();
  QVERIFY(f.doc.texelParams(5) == x0);
}

void LobeEditorTest::saysWhetherTheFitIsEditable() {
  Fixture f;
  LobeEditor editor(&f.doc);
  editor.show();
  auto* label = editor.findChild<QLabel*>("constraintLabel");
  QVERIFY(label);
  QVERIFY(label->text().startsWith("Unconstrained fit"));
  Project p = test::handMadeProject(f.doc, kJ, kNp);
  p.settings.editable = true;
  f.doc.setProject(p);
  f.doc.setPickedTexel(5);
  QVERIFY(label->text().startsWith("Editable fit"));
}

QTEST_MAIN(LobeEditorTest)
#include "LobeEditorTest.moc"

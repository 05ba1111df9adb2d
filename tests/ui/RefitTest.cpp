// "Refit from here": after a bad edit made through the editor, the button
// optimises the texel from its edited parameters on the worker thread; the
// texel's E_err (Eq. 10, recomputed here by the scalar reference) falls below
// the edited state's, and the refit is one undoable step.

#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QUndoStack>
#include <QtTest>

#include "FitTestUtil.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/fit/FitController.h"

using namespace lobe;
using namespace lobe::ui;

class RefitTest : public QObject {
  Q_OBJECT

 private slots:
  void refitLowersTheErrorOfABadEdit();
};

void RefitTest::refitLowersTheErrorOfABadEdit() {
  StudioDocument doc;
  doc.openInput("@default:4");
  doc.setProject(test::handMadeProject(doc, 2, 1));
  doc.setPickedTexel(6);
  LobeEditor editor(&doc);
  editor.show();
  const ParameterLayout L = doc.layout();
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  auto* refit = editor.findChild<QPushButton*>("refit");
  QVERIFY(table && refit);

  const double e0 = test::texelError(doc, 6, doc.texelParams(6));
  // A bad edit: lobe 1's red coefficient to the bound, its bandwidth to 30.
  table->item(0, 1)->setData(Qt::EditRole, 1e6);  // clamped to the mu bound
  table->item(0, 6)->setData(Qt::EditRole, 30.0);
  QCOMPARE(doc.undoStack()->count(), 2);
  const std::vector<double> bad = doc.texelParams(6);
  QVERIFY(bad[L.lambda(0, 0)] == 30.0);
  const double eBad = test::texelError(doc, 6, bad);
  QVERIFY2(eBad > e0, qPrintable(QString("edit: E_err %1 -> %2").arg(e0).arg(eBad)));
  const std::vector<double> neighbour = doc.texelParams(5);

  QSignalSpy refined(editor.fitController(), &FitController::refined);
  QSignalSpy failed(editor.fitController(), &FitController::failed);
  QTest::mouseClick(refit, Qt::LeftButton);
  QVERIFY(doc.busy());
  QVERIFY2(refined.wait(120000),
           qPrintable(failed.isEmpty() ? "no result" : failed.front().front().toString()));
  QVERIFY(!doc.busy());
  const double eAfter = test::texelError(doc, 6, doc.texelParams(6));
  qInfo("E_err: hand-made %.6g, after the bad edit %.6g, after the refit %.6g", e0, eBad, eAfter);
  QVERIFY2(eAfter < eBad, qPrintable(QString("%1 -> %2").arg(eBad).arg(eAfter)));
  // The controller's own before/after agree with the reference (float backend).
  const auto before = refined.front().at(1).value<QVector<double>>();
  const auto after = refined.front().at(2).value<QVector<double>>();
  QVERIFY(std::abs(before[0] - eBad) <= 1e-3 * eBad);
  QVERIFY(std::abs(after[0] - eAfter) <= 1e-3 * eAfter + 1e-9);
  QVERIFY(doc.texelParams(5) == neighbour);  // only the edited texel moved

  // One undo step back to the bad edit, exactly; redo returns the refit.
  QCOMPARE(doc.undoStack()->count(), 3);
  const std::vector<double> refitted = doc.texelParams(6);
  doc.undoStack()->undo();
  QVERIFY(doc.texelParams(6) == bad);
  doc.undoStack()->redo();
  QVERIFY(doc.texelParams(6) == refitted);
}

QTEST_MAIN(RefitTest)
#include "RefitTest.moc"

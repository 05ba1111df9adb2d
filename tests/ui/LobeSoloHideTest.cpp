// Solo and hide of lobes in the lobe editor: the BTF view, the fitted
// hemisphere disc and the great-circle plot show exactly the sum of the shown
// lobes' mu_j G_j, with G_j from core's per-lobe evaluation (LobeProduct.h),
// for solo of j, hide of j and their combinations; solo and hide are view
// state, so the undo stack and the modified flag do not see them.

#include <QLabel>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QToolButton>
#include <QUndoStack>
#include <QtTest>
#include <cmath>
#include <set>

#include "FitTestUtil.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/ui/StudioDocument.h"
#include "lobe/ui/edit/LobeEditor.h"
#include "lobe/ui/views/BtfView.h"
#include "lobe/ui/views/GreatCirclePlot.h"
#include "lobe/ui/views/HemisphereView.h"

using namespace lobe;
using namespace lobe::ui;

namespace {

constexpr int kJ = 3, kNp = 2, kTexel = 5;

// sum over the lobes in `shown` of mu_j G_j(l, v): Eq. (8) term by term,
// G_j of Eq. (4) by core's lobeProducts.
Eigen::Vector3d sumOfLobes(const ParameterLayout& L, const std::vector<double>& x,
                           const Eigen::Vector3d& l, const Eigen::Vector3d& v,
                           const std::set<int>& shown) {
  std::vector<Eigen::Vector3d> psi(std::size_t(L.Np));
  for (int n = 0; n < L.Np; ++n) psi[n] = model::psi(x[L.alpha(n, 0)], x[L.alpha(n, 1)], l, v);
  const model::UnitCentres xi(L, x.data());
  std::vector<double> G(std::size_t(L.J));
  model::lobeProducts(L, x.data(), xi, psi.data(), G.data());
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();
  for (int j : shown)
    for (int c = 0; c < 3; ++c) rho[c] += x[L.mu(j, c)] * G[std::size_t(j)];
  return rho;
}

bool near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  return (a - b).cwiseAbs().maxCoeff() <= tol * (1.0 + b.cwiseAbs().maxCoeff());
}

struct Case {
  const char* name;
  std::set<int> solo, hide, shown;
};

}  // namespace

class LobeSoloHideTest : public QObject {
  Q_OBJECT

 private slots:
  void viewsShowTheSumOfTheShownLobes();
  void soloAndHideAreNotEdits();
};

void LobeSoloHideTest::viewsShowTheSumOfTheShownLobes() {
  StudioDocument doc;
  doc.openInput("@default:4");
  doc.setProject(test::handMadeProject(doc, kJ, kNp));
  doc.setPickedTexel(kTexel);
  doc.setDisplayMode(DisplayMode::Fitted);
  doc.setPair(3, 7);
  LobeEditor editor(&doc);
  BtfView btf(&doc);
  HemisphereView disc(&doc, HemisphereRole::Light, HemisphereView::Content::Fitted);
  GreatCirclePlot plot(&doc);
  auto* solo = editor.findChild<QToolButton*>("soloLobe");
  auto* hide = editor.findChild<QToolButton*>("hideLobe");
  auto* all = editor.findChild<QToolButton*>("showEveryLobe");
  auto* table = editor.findChild<QTableWidget*>("lobeTable");
  QVERIFY(solo && hide && all && table);

  const ParameterLayout L = doc.layout();
  const Sampling& S = doc.sampling();
  const Eigen::Vector3d l = S.lights()[3].w, v = S.views()[7].w;
  const std::vector<Case> cases = {
      {"every lobe", {}, {}, {0, 1, 2}},
      {"solo 2", {1}, {}, {1}},
      {"hide 2", {}, {1}, {0, 2}},
      {"solo 1 and 3", {0, 2}, {}, {0, 2}},
      {"solo 1 and 3, hide 3", {0, 2}, {2}, {0}},
      {"solo 2, hide 2", {1}, {1}, {}},
      {"hide 1 and 3", {}, {0, 2}, {1}},
  };
  for (const Case& c : cases) {
    all->click();
    QVERIFY(doc.showsEveryLobe());
    // Through the editor's buttons, on the current lobe's row.
    for (int j : c.solo) {
      editor.setCurrentLobe(j);
      QVERIFY(!solo->isChecked());
      solo->click();
    }
    for (int j : c.hide) {
      editor.setCurrentLobe(j);
      hide->click();
      QVERIFY(hide->isChecked());
    }
    for (int j = 0; j < kJ; ++j) {
      QCOMPARE(doc.lobeShown(j), c.shown.count(j) == 1);
      QCOMPARE(table->item(j, 0)->font().strikeOut(), c.shown.count(j) == 0);
    }
    // The BTF view: every texel (floats).
    for (int t = 0; t < doc.width() * doc.height(); ++t) {
      const Eigen::Vector3d want = sumOfLobes(L, doc.texelParams(t), l, v, c.shown);
      QVERIFY2(near(btf.shownValue(t % doc.width(), t / doc.width()), want, 1e-6),
               qPrintable(QString("%1: texel %2").arg(c.name).arg(t)));
    }
    // The fitted light hemisphere: at every measured light and between them.
    const std::vector<double> x = doc.texelParams(kTexel);
    for (int i = 0; i < S.lightCount(); ++i) {
      const Eigen::Vector3d want = sumOfLobes(L, x, S.lights()[std::size_t(i)].w, v, c.shown);
      QVERIFY2(near(disc.sampleValue(i), want, 1e-12), qPrintable(QString(c.name)));
      const Eigen::Vector3d w =
          (S.lights()[std::size_t(i)].w + Eigen::Vector3d(0.05, -0.03, 0.0)).normalized();
      QVERIFY2(near(disc.valueAt(w), sumOfLobes(L, x, w, v, c.shown), 1e-12),
               qPrintable(QString(c.name)));
    }
    // The great-circle plot, light moving.
    for (double t = 0.0; t <= 180.0; t += 7.5)
      QVERIFY2(near(plot.fittedAt(t), sumOfLobes(L, x, plot.pointAt(t), v, c.shown), 1e-12),
               qPrintable(QString("%1: t = %2").arg(c.name).arg(t)));
    if (c.shown.empty()) QVERIFY(btf.shownValue(1, 1).isZero());
  }
}

void LobeSoloHideTest::soloAndHideAreNotEdits() {
  StudioDocument doc;
  doc.openInput("@default:4");
  doc.setProject(test::handMadeProject(doc, kJ, kNp));
  doc.setPickedTexel(kTexel);
  QTemporaryDir dir;
  doc.saveProject(dir.filePath("solo.lobe"));  // saved: not modified, the stack clean
  QVERIFY(!doc.isModified());
  LobeEditor editor(&doc);
  auto* solo = editor.findChild<QToolButton*>("soloLobe");
  auto* hide = editor.findChild<QToolButton*>("hideLobe");
  auto* se = editor.findChild<QLabel*>("seLabel");
  const QString se0 = se->text();
  const std::vector<double> x0 = doc.texelParams(kTexel);

  editor.setCurrentLobe(1);
  solo->click();
  editor.setCurrentLobe(2);
  hide->click();
  QCOMPARE(doc.undoStack()->count(), 0);
  QVERIFY(!doc.isModified());
  QVERIFY(doc.texelParams(kTexel) == x0);  // the parameters are untouched
  QCOMPARE(se->text(), se0);               // the SE ratio is the whole model's

  // An edit under solo is an edit of the parameters; undo and redo keep the solo.
  const ParameterLayout L = doc.layout();
  editor.apply({{LobeEditor::Field{LobeEditor::Field::Lambda, 1, 0, 0}, 9.5}}, "edit");
  QCOMPARE(doc.undoStack()->count(), 1);
  QCOMPARE(doc.texelParams(kTexel)[L.lambda(1, 0)], 9.5);
  hide->click();  // lobe 3 shown again: still no undo step
  QCOMPARE(doc.undoStack()->count(), 1);
  doc.undoStack()->undo();
  QVERIFY(doc.texelParams(kTexel) == x0);
  QVERIFY(doc.lobeSoloed(1) && !doc.lobeHidden(2));
  QVERIFY(!doc.isModified());
  doc.undoStack()->redo();
  QCOMPARE(doc.texelParams(kTexel)[L.lambda(1, 0)], 9.5);
  QVERIFY(doc.lobeSoloed(1));
  // The shown lobes' parameters are the texel's with the others' mu at 0.
  const std::vector<double> shown = doc.shownParams(kTexel), stored = doc.texelParams(kTexel);
  for (int i = 0; i < L.size(); ++i) {
    const bool zeroed = (i < L.mu(0, 0) + 3 || (i >= L.mu(2, 0) && i < L.mu(2, 0) + 3));
    QCOMPARE(shown[std::size_t(i)], zeroed ? 0.0 : stored[std::size_t(i)]);
  }
  // A project of another J clears solo and hide.
  doc.setProject(test::handMadeProject(doc, 2, kNp));
  QVERIFY(doc.showsEveryLobe() && !doc.lobeSoloed(1));
}

QTEST_MAIN(LobeSoloHideTest)
#include "LobeSoloHideTest.moc"

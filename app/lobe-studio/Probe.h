#pragma once
// lobe-studio --probe [PATH]: how fast the window comes up and switches view
// mode, measured in the real application (docs/BENCHMARKS.md). Prints one
// JSON object and quits:
//   first_paint_ms     process start to the main window's first paint
//   input_ready_ms     process start to PATH opened (input prepared, views built)
//   mode_switch_ms     the action of key 1/2/3/4 triggered to the BTF view
//                      repainted and no event pending, over 12 switches
//                      (2, 3, 4, 1, ...: median, max and each)

#include <QElapsedTimer>
#include <QString>

namespace lobe::ui {
class MainWindow;
}

namespace lobe::studio {

// `sinceStart` runs from the top of main(); call before window.show().
void startProbe(lobe::ui::MainWindow& window, const QString& target, QElapsedTimer sinceStart);

}  // namespace lobe::studio

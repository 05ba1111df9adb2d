#pragma once
// `lobe report`: error against run time for fit reports and baseline points (docs/CLI.md).
namespace lobe::cli {
// lobe report REPORT.json [REPORT2.json ...] -o PLOT.svg|PLOT.png [--title T] [--labels A,B,...]
//     [--width W] [--height H]. Throws lobe::InputError for bad usage or a bad report (exit 2).
int cmdReport(int argc, char** argv);
}  // namespace lobe::cli

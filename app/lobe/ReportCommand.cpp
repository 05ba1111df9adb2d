// `lobe report`: reads fit reports (`fit --report`, `eval --json`) and single-point reports
// (baselines), and draws error against wall time as SVG or PNG (lobe/metrics/ErrorTimePlot.h).

#include "ReportCommand.h"
#include "CliArgs.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lobe/metrics/ErrorTimePlot.h"
#include "lobe/util/Error.h"

namespace lobe::cli {
namespace {

std::vector<std::string> splitCommas(const std::string& list) {
  std::vector<std::string> items;
  for (std::size_t pos = 0; pos <= list.size();) {
    const std::size_t comma = std::min(list.find(',', pos), list.size());
    items.push_back(list.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return items;
}

// 200 px keeps room for the axes' text; 8192 px bounds the PNG's supersampled canvas.
int imageSize(const std::string& option, const std::string& value) {
  char* end = nullptr;
  const long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || *end || v < 200 || v > 8192)
    throw InputError("report: option " + option + " expects pixels in 200..8192, got '" + value +
                     "'");
  return int(v);
}

}  // namespace

int cmdReport(int argc, char** argv) {
  // A bad size is reported where it stands on the command line.
  const Args a(argc, argv, 2, *findCommand("report"),
               "report: ", [](const std::string& option, const std::string& value) {
                 if (option == "--width" || option == "--height") imageSize(option, value);
               });
  const std::vector<std::string>& files = a.positional();
  const std::string output = a.get("-o");
  const std::string title = a.get("--title");
  const std::vector<std::string> labels =
      a.has("--labels") ? splitCommas(a.get("--labels")) : std::vector<std::string>();
  const int width = a.has("--width") ? imageSize("--width", a.get("--width")) : 960;
  const int height = a.has("--height") ? imageSize("--height", a.get("--height")) : 600;
  if (output.empty()) throw InputError("report: -o PLOT.svg|PLOT.png is required");
  // Checked before any report is read, so a typo costs no work.
  std::string ext = std::filesystem::path(output).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".svg" && ext != ".png")
    throw InputError(output + ": unknown plot format '" + ext + "' (use .svg or .png)");
  if (files.empty()) throw InputError("report: expected one or more REPORT.json files");

  const metrics::ErrorTimePlot plot = metrics::ErrorTimePlot::fromFiles(files, labels, title);
  plot.write(output, width, height);
  std::printf("%s\n", output.c_str());
  return 0;
}

}  // namespace lobe::cli

// Texel-major store building at capture sizes (docs/BENCHMARKS.md):
//
//   store_bench folder DIR [BUDGET_GB]       an image folder (e.g. `lobe sample --layout ubo2003
//   --size 256`) store_bench dome1 WORKDIR [BUDGET_GB] [K] a synthetic UBO2014-size DFMF .btf:
//   400^2 texels,
//                                            151 x 151 "Dome 1" directions, K components per
//                                            channel, written by the test writer, then loaded
//
// Prints wall seconds of each phase, the peak RSS of the process and the store's size.

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "lobe/btf/TexelStore.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/StoreBuild.h"
#include "lobe/io/Ubo2014Writer.h"

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double peakRssGiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / (1024.0 * 1024.0);
}

// docs/FORMATS.md item 10: the UBO2014 "Dome 1" rings, 151 directions.
std::vector<lobe::Direction> dome1() {
  const double theta[] = {0, 11, 23.5, 30, 37.5, 45, 52.5, 60, 67.5, 75};
  const int count[] = {1, 6, 12, 12, 12, 18, 18, 24, 24, 24};
  const double offset[] = {0, 15, 0, 15, 0, 0, 7.5, 0, 7.5, 0};
  std::vector<lobe::Direction> d;
  for (int r = 0; r < 10; ++r)
    for (int a = 0; a < count[r]; ++a)
      d.push_back(lobe::Direction::fromDegrees(theta[r], offset[r] + 360.0 * a / count[r]));
  return d;
}

void build(const lobe::io::BtfSource& src, const std::string& storePath, double budgetGiB) {
  lobe::StoreBuildOptions o;
  o.memoryBudgetBytes = std::size_t(budgetGiB * double(std::size_t(1) << 30));
  const auto t = Clock::now();
  const lobe::TexelStore s = lobe::io::buildStore(src, storePath, o);
  std::printf("store: %dx%d texels, %d pairs, %.2f GB, built in %.1f s (budget %.1f GiB)\n",
              s.width(), s.height(), s.pairCount(), double(s.dataBytes()) / 1e9, since(t),
              budgetGiB);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: store_bench folder DIR [BUDGET_GB] | dome1 WORKDIR [BUDGET_GB] [K]\n");
    return 2;
  }
  const std::string mode = argv[1], where = argv[2];
  const double budget = argc > 3 ? std::atof(argv[3]) : 2.0;
  try {
    if (mode == "folder") {
      auto t = Clock::now();
      const auto src = lobe::io::openImageFolder(where);
      std::printf("open: %.2f s (%d images)\n", since(t), src->pairCount());
      build(*src, (std::filesystem::temp_directory_path() / "store_bench_folder.lbtf").string(),
            budget);
      std::filesystem::remove(std::filesystem::temp_directory_path() / "store_bench_folder.lbtf");
    } else if (mode == "dome1") {
      const int k = argc > 4 ? std::atoi(argv[4]) : 16;
      const int W = 400, H = 400;
      const lobe::Sampling dome(dome1(), dome1());
      std::filesystem::create_directories(where);
      const std::string btf = where + "/dome1.btf";
      // Smooth, decaying factors (like a real factorisation's leading terms).
      std::array<lobe::io::Ubo2014Factor, 3> ch;
      for (int c = 0; c < 3; ++c) {
        auto& f = ch[std::size_t(c)];
        f.k = k;
        f.U.resize(std::size_t(dome.pairCount()) * k);
        for (int r = 0; r < dome.pairCount(); ++r)
          for (int j = 0; j < k; ++j)
            f.U[std::size_t(r) * k + j] = float(std::cos(0.001 * r * (j + 1) + c) / (1.0 + j));
        f.sxvRows = [k, W, c](std::size_t row0, std::size_t count, float* out) {
          for (std::size_t i = 0; i < count; ++i) {
            const double x = double((row0 + i) % W), y = double((row0 + i) / W);
            for (int j = 0; j < k; ++j)
              out[i * k + std::size_t(j)] =
                  float((j == 0 ? 0.5 : 0.1) * std::sin(0.05 * x * (j + 1) + 0.03 * y + c));
          }
        };
      }
      auto t = Clock::now();
      lobe::io::writeUbo2014DfmfFactors(btf, W, H, dome, ch, 0);
      std::printf("write .btf: %.1f s, %.1f MB\n", since(t),
                  double(std::filesystem::file_size(btf)) / 1e6);
      t = Clock::now();
      const auto src = lobe::io::openUbo2014(btf);
      std::printf("open: %.2f s\n", since(t));
      build(*src, where + "/dome1.lbtf", budget);
      std::filesystem::remove(where + "/dome1.lbtf");
    } else {
      std::fprintf(stderr, "store_bench: unknown mode %s\n", mode.c_str());
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "store_bench: %s\n", e.what());
    return 1;
  }
  std::printf("peak RSS: %.2f GiB\n", peakRssGiB());
  return 0;
}

// The error-against-time trace of `lobe fit --report` tells the truth within a
// level: once a level's error has been measured, the trace never jumps back up
// (the end game of a colour class used to report the level as if the class had
// not been solved yet, and a level's first points carried the coarser level's
// lower error).

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "CliRun.h"

namespace {

using lobe::testing::CliResult;

class CliTrace : public lobe::testing::CliTest {};

TEST_F(CliTrace, WithinALevelTheErrorNeverJumpsBackUp) {
  // The embedded sample at J = 4 (about 6 s): its levels above 16 texels get the
  // candidate starts, the solve and the end game in colour classes, and the
  // finest lasts long enough for several trace points (two a second).
  const CliResult r =
      lobe("fit @default --lobes 4 -o " + path("p.lobe") + " --report " + path("r.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(path("r.json"));
  const nlohmann::json report = nlohmann::json::parse(in);
  std::map<int, std::vector<double>> byLevel;
  for (const nlohmann::json& p : report.at("trace"))
    byLevel[p.at("level").get<int>()].push_back(p.at("se_ratio_percent").get<double>());
  // The trace samples twice a second, so the quick coarse levels may be missing;
  // the finest (32x32) must be there with several points.
  const int finest = int(report.at("levels").size()) - 1;
  ASSERT_EQ(finest, 5);
  ASSERT_GE(byLevel[finest].size(), 4u);
  for (const auto& [level, se] : byLevel) {
    // Before its first measurement a level counts as the zero model.
    std::size_t first = 0;
    while (first < se.size() && se[first] >= 100.0) ++first;
    // A quick level may have been sampled only before its first measurement.
    if (level != finest && first == se.size()) continue;
    ASSERT_LT(first, se.size()) << "level " << level;
    for (std::size_t k = first + 1; k < se.size(); ++k)
      EXPECT_LE(se[k], se[k - 1] * 1.02 + 1e-9)
          << "level " << level << ", point " << k << ": " << se[k - 1] << " -> " << se[k];
  }
  EXPECT_NEAR(byLevel.at(finest).back(), report.at("se_ratio_percent").get<double>(),
              0.02 * report.at("se_ratio_percent").get<double>());
}

}  // namespace

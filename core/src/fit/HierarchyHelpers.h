#pragma once
// Helpers shared by HierarchicalFitter's sources (private to core/src/fit).

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/HierarchicalFitter.h"

namespace lobe::hierarchy {

// Rows per band: whole rows, at least one, about bandTexels texels.
inline int bandRows(const TexelStore& s, std::size_t bandTexels) {
  return int(
      std::clamp<std::size_t>(bandTexels / std::size_t(s.width()), 1, std::size_t(s.height())));
}

// The serial sum of a level's errors: the same total for any thread count.
inline double sum(const std::vector<double>& v) {
  double e = 0.0;
  for (double x : v) e += x;
  return e;
}

// The event that ends a level: its final error, every texel done (a trace keeps
// every such event, HierarchyEvent::levelEnd).
inline HierarchyEvent levelEndEvent(std::string stage, int level, int levelCount, int pass,
                                    int texels, double seconds, double E, double seRatioPercent) {
  HierarchyEvent e;
  e.stage = std::move(stage);
  e.level = level;
  e.levelCount = levelCount;
  e.pass = pass;
  e.texelsDone = e.texelsTotal = texels;
  e.seconds = seconds;
  e.E = E;
  e.seRatioPercent = seRatioPercent;
  e.levelEnd = true;
  return e;
}

}  // namespace lobe::hierarchy

#pragma once
// Helpers shared by HierarchicalFitter's sources (private to core/src/fit).

#include <algorithm>
#include <cstddef>
#include <vector>

#include "lobe/btf/TexelStore.h"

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

}  // namespace lobe::hierarchy

#pragma once
// What the CLI and the GUI accept as INPUT (docs/CLI.md): `@default` (the
// embedded sample), `@MATERIAL[:SIZE]` (the generator's materials), an image
// folder, a UBO2014 `.btf` or a native `.lbtf` store.

#include <memory>
#include <string>

#include "lobe/btf/TexelStore.h"
#include "lobe/io/BtfSource.h"

namespace lobe::io {

// Throws InputError("<spec>: <problem>").
std::unique_ptr<BtfSource> openInput(const std::string& spec, const ReadOptions& options = {});

// The texel-major store of a source: a native version-2 store is mapped as
// it is; anything else goes through the cache (built once, reused while the
// input is unchanged).
TexelStore inputStore(const BtfSource& source, const StoreBuildOptions& options = {});

// The pair whose light and view are nearest to the given directions (in
// degrees), and the angles (degrees) by which light and view miss.
struct NearestPair {
  int k = 0, light = 0, view = 0;
  double lightMissDeg = 0.0, viewMissDeg = 0.0;
};
NearestPair nearestPair(const Sampling& sampling, const Direction& light, const Direction& view);

}  // namespace lobe::io

#pragma once
// Texel stores built from a BtfSource (btf/TexelStore.h has the file layout):
// buildStore transposes raw data, one image per pair, into the texel-major store
// while streaming, with peak memory bounded by StoreBuildOptions' budget rather
// than by the input size; openCachedStore keeps one such store per input in the
// cache directory.

#include <cstdint>
#include <string>

#include "lobe/btf/Btf.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/io/BtfSource.h"

namespace lobe::io {

// Streams `source` into a new store at `path` (atomically) and maps it.
TexelStore buildStore(const BtfSource& source, const std::string& path,
                      const StoreBuildOptions& options = {});
// Writes an in-memory BTF as a store (tests, generated inputs).
TexelStore writeStore(const Btf& btf, const std::string& path, std::uint64_t signature = 0,
                      int reductions = 0);

// The store of `source` in the cache directory, reused when its signature
// matches the source's and rebuilt otherwise.
TexelStore openCachedStore(const BtfSource& source, const StoreBuildOptions& options = {});

}  // namespace lobe::io

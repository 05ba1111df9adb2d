#pragma once
// The file container of projects and checkpoints: a JSON description and
// numeric blocks, written atomically (temporary file, fsync, rename), so a
// crash or `kill -9` at any moment leaves either the old file or the new one.
//
//   offset  type           field
//   0       char[8]        magic "LOBEPRJ2"
//   8       u64            J, the length of the JSON text
//   16      char[J]        JSON (UTF-8); "blocks": [{"name": s, "count": n}, ...]
//   ...     zero padding to a multiple of 8
//   ...     f64[n] each    the blocks in order, little endian
//   ...     u64            FNV-1a of everything before it (detects damage)

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace lobe {

struct Container {
  nlohmann::json meta = nlohmann::json::object();
  std::vector<std::pair<std::string, std::vector<double>>> blocks;

  const std::vector<double>* block(const std::string& name) const;
};

// Throws WorkError when the file cannot be written.
void writeContainer(const std::string& path, const Container& c);
// Throws InputError("<path>: <problem>") for a missing, truncated or damaged file.
Container readContainer(const std::string& path);
// True if the file starts with the container's magic.
bool looksLikeContainer(const std::string& path);

}  // namespace lobe

#pragma once
// Checkpoint files of a hierarchical fit (project/Container.h): the HierarchyState
// with an identity (the fit's settings and the input's signature) that
// readCheckpoint checks, so that --resume continues only the fit it belongs to.

#include <nlohmann/json.hpp>
#include <string>

#include "lobe/fit/HierarchicalFitter.h"

namespace lobe {

void writeCheckpoint(const std::string& path, const HierarchyState& state,
                     const nlohmann::json& identity);
HierarchyState readCheckpoint(const std::string& path, const nlohmann::json& identity);

}  // namespace lobe

#include "lobe/gpu/ParameterMips.h"

#include <algorithm>
#include <string>

#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::gpu {

ParameterMips ParameterMips::fromProject(const Project& project) {
  std::vector<ParameterMip> levels;
  levels.push_back({project.width, project.height, project.params});
  for (auto it = project.levels.rbegin(); it != project.levels.rend(); ++it)
    levels.push_back({it->width, it->height, it->params});
  return ParameterMips(project.settings.layout(), std::move(levels));
}

ParameterMips::ParameterMips(const ParameterLayout& layout, std::vector<ParameterMip> finestFirst)
    : layout_(layout), pyramidLevels_(int(finestFirst.size())) {
  for (std::size_t m = 0; m < finestFirst.size(); ++m) {
    ParameterMip& level = finestFirst[m];
    const std::size_t expected =
        std::size_t(level.width) * std::size_t(level.height) * std::size_t(layout.size());
    if (level.width <= 0 || level.height <= 0 || level.params.size() != expected)
      throw InputError("parameter level " + std::to_string(m) + " holds " +
                       std::to_string(level.params.size()) + " numbers, expected " +
                       std::to_string(expected));
    if (m > 0) {
      const ParameterMip& finer = mips_.back();
      if (level.width != std::max(1, finer.width / 2) ||
          level.height != std::max(1, finer.height / 2))
        break;  // leaves GL's floor(size / 2) chain: this and every coarser level stay out
    }
    level.params = quantiseToHalf(layout, level.params);
    mips_.push_back(std::move(level));
  }
}

int ParameterMips::mipOfLevel(int level) const {
  const int m = pyramidLevels_ - 1 - level;
  return level >= 0 && m >= 0 && m < count() ? m : -1;
}

}  // namespace lobe::gpu

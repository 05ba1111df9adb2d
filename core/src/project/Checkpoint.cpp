#include "lobe/project/Checkpoint.h"

#include "lobe/project/Container.h"
#include "lobe/util/Error.h"

namespace lobe {

void writeCheckpoint(const std::string& path, const HierarchyState& s,
                     const nlohmann::json& identity) {
  Container c;
  c.meta["format"] = "lobe-checkpoint";
  c.meta["identity"] = identity;
  c.meta["level"] = s.level;
  c.meta["upsampled"] = s.upsampled;
  c.meta["pass"] = s.pass;
  c.meta["band"] = s.band;
  c.meta["seconds"] = s.seconds;
  c.meta["pass_start_e"] = s.passStartE;
  c.meta["done"] = s.done;
  c.meta["abnormal"] = s.abnormal;
  c.meta["levels"] = s.params.size();
  nlohmann::json stats = nlohmann::json::array();
  for (const LevelStats& l : s.stats)
    stats.push_back({{"level", l.level},
                     {"width", l.width},
                     {"height", l.height},
                     {"passes", l.passes},
                     {"seconds", l.seconds},
                     {"se_ratio_percent", l.seRatioPercent}});
  c.meta["stats"] = stats;
  for (std::size_t i = 0; i < s.params.size(); ++i) {
    c.blocks.emplace_back("params" + std::to_string(i), s.params[i]);
    c.blocks.emplace_back("errors" + std::to_string(i), s.errors[i]);
  }
  c.blocks.emplace_back("valid", std::vector<double>(s.valid.begin(), s.valid.end()));
  c.meta["seed_lobes"] = s.seedLobes;
  c.meta["seed_levels"] = s.seed.size();
  for (std::size_t i = 0; i < s.seed.size(); ++i)
    c.blocks.emplace_back("seed" + std::to_string(i), s.seed[i]);
  writeContainer(path, c);
}

HierarchyState readCheckpoint(const std::string& path, const nlohmann::json& identity) {
  const Container c = readContainer(path);
  if (c.meta.value("format", "") != "lobe-checkpoint")
    throw InputError(path + ": not a checkpoint");
  if (c.meta.value("identity", nlohmann::json()) != identity)
    throw InputError(path +
                     ": the checkpoint belongs to a different input or different settings; "
                     "remove it or fit without --resume");
  HierarchyState s;
  try {
    s.level = c.meta.at("level").get<int>();
    s.upsampled = c.meta.at("upsampled").get<bool>();
    s.pass = c.meta.at("pass").get<int>();
    s.band = c.meta.at("band").get<int>();
    s.seconds = c.meta.at("seconds").get<double>();
    s.passStartE = c.meta.at("pass_start_e").get<double>();
    s.done = c.meta.at("done").get<bool>();
    s.abnormal = c.meta.value("abnormal", 0);  // absent in checkpoints of 0.1.0 before it
    const std::size_t levels = c.meta.at("levels").get<std::size_t>();
    for (const auto& l : c.meta.at("stats"))
      s.stats.push_back({l.at("level").get<int>(), l.at("width").get<int>(),
                         l.at("height").get<int>(), l.at("passes").get<int>(),
                         l.at("seconds").get<double>(), l.at("se_ratio_percent").get<double>()});
    for (std::size_t i = 0; i < levels; ++i) {
      const auto* p = c.block("params" + std::to_string(i));
      const auto* e = c.block("errors" + std::to_string(i));
      if (!p || !e) throw InputError(path + ": level " + std::to_string(i) + " is missing");
      s.params.push_back(*p);
      s.errors.push_back(*e);
    }
    if (const auto* v = c.block("valid")) s.valid.assign(v->begin(), v->end());
    s.seedLobes = c.meta.value("seed_lobes", 0);
    for (std::size_t i = 0; i < c.meta.value("seed_levels", std::size_t(0)); ++i) {
      const auto* p = c.block("seed" + std::to_string(i));
      if (!p) throw InputError(path + ": seed level " + std::to_string(i) + " is missing");
      s.seed.push_back(*p);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed checkpoint (" + std::string(e.what()) + ")");
  }
  return s;
}

}  // namespace lobe

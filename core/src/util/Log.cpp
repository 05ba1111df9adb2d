#include "lobe/util/Log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace lobe::log {
namespace {
std::atomic<Level> gLevel{Level::Warning};
std::mutex gMutex;
std::function<void(Level, const std::string&)> gSink;

const char* levelName(Level l) {
  switch (l) {
    case Level::Debug:
      return "debug";
    case Level::Info:
      return "info";
    case Level::Warning:
      return "warning";
    case Level::Error:
      return "error";
    default:
      return "";
  }
}
}  // namespace

void setLevel(Level l) {
  gLevel = l;
}
Level level() {
  return gLevel;
}

void setSink(std::function<void(Level, const std::string&)> sink) {
  std::lock_guard lock(gMutex);
  gSink = std::move(sink);
}

void write(Level l, const std::string& message) {
  if (l < gLevel.load()) return;
  std::lock_guard lock(gMutex);
  if (gSink) {
    gSink(l, message);
    return;
  }
  std::fprintf(stderr, "lobe: %s: %s\n", levelName(l), message.c_str());
}

}  // namespace lobe::log

#pragma once
// The project logger: one sink, levels, thread-safe. No stray printf.

#include <functional>
#include <string>

namespace lobe::log {

enum class Level { Debug = 0, Info = 1, Warning = 2, Error = 3, Off = 4 };

void setLevel(Level level);
Level level();
// Replaces the sink (default: stderr, "lobe: warning: ..."). Used by the GUI and tests.
void setSink(std::function<void(Level, const std::string&)> sink);
void write(Level level, const std::string& message);

inline void debug(const std::string& m) {
  write(Level::Debug, m);
}
inline void info(const std::string& m) {
  write(Level::Info, m);
}
inline void warning(const std::string& m) {
  write(Level::Warning, m);
}
inline void error(const std::string& m) {
  write(Level::Error, m);
}

}  // namespace lobe::log

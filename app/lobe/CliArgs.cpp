#include "CliArgs.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "lobe/util/Error.h"

namespace lobe::cli {
namespace {

bool isOption(const std::string& a, OptionSyntax syntax) {
  const bool dashWord = a.size() > 1 && a[0] == '-';
  const bool digitSecond = dashWord && std::isdigit(static_cast<unsigned char>(a[1]));
  switch (syntax) {
    case OptionSyntax::LongOrShort:
      return a.rfind("--", 0) == 0 || (a.size() == 2 && dashWord && !digitSecond);
    case OptionSyntax::NotDigit:
      return dashWord && !digitSecond;
    case OptionSyntax::AnyDash:
      return dashWord;
  }
  return false;
}

bool contains(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

}  // namespace

Args::Args(int argc, char** argv, int first, const std::vector<std::string>& flags,
           const std::vector<std::string>& valued, std::string command, OptionSyntax syntax,
           const ValueCheck& check)
    : command_(std::move(command)) {
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (!isOption(a, syntax)) {
      positional_.push_back(a);
    } else if (contains(flags, a)) {
      options_[a] = "";
    } else if (contains(valued, a)) {
      if (i + 1 >= argc) throw InputError(command_ + "option " + a + " needs a value");
      options_[a] = argv[++i];
      if (check) check(a, options_[a]);
    } else {
      throw InputError(command_ + "unknown option " + a);
    }
  }
}

std::string Args::get(const std::string& k, const std::string& def) const {
  const auto it = options_.find(k);
  return it == options_.end() ? def : it->second;
}

long Args::integer(const std::string& k, long def, long lo, long hi) const {
  if (!has(k)) return def;
  const std::string v = get(k);
  char* end = nullptr;
  const long r = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || r < lo || r > hi)
    throw InputError(command_ + "option " + k + " expects an integer in " + std::to_string(lo) +
                     ".." + std::to_string(hi) + ", got '" + v + "'");
  return r;
}

double Args::number(const std::string& k, double def) const {
  if (!has(k)) return def;
  const std::string v = get(k);
  char* end = nullptr;
  const double r = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || !std::isfinite(r) || r < 0)
    throw InputError(command_ + "option " + k + " expects a non-negative number, got '" + v + "'");
  return r;
}

std::string Args::onlyPositional(const char* what) const {
  if (positional_.size() != 1) throw InputError(command_ + "expected one " + what);
  return positional_[0];
}

Direction parseDirection(const std::string& option, const std::string& value,
                         const std::string& command) {
  const auto comma = value.find(',');
  char* end = nullptr;
  const std::string a = value.substr(0, comma);
  const double theta = std::strtod(a.c_str(), &end);
  bool ok = comma != std::string::npos && !a.empty() && !*end;
  const std::string b = ok ? value.substr(comma + 1) : "";
  const double phi = std::strtod(b.c_str(), &end);
  ok = ok && !b.empty() && !*end && std::isfinite(theta) && std::isfinite(phi) && theta >= 0 &&
       theta <= 90;
  if (!ok)
    throw InputError(command + "option " + option +
                     " expects THETA,PHI in degrees (theta 0..90), got '" + value + "'");
  return Direction::fromDegrees(theta, phi);
}

}  // namespace lobe::cli

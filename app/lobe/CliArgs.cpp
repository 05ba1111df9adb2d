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

const OptionSpec* findOption(const CommandSpec& spec, const std::string& name) {
  for (const OptionSpec& o : spec.options)
    if (o.name == name) return &o;
  return nullptr;
}

}  // namespace

Args::Args(int argc, char** argv, int first, const CommandSpec& spec, std::string prefix,
           const ValueCheck& check)
    : command_(std::move(prefix)) {
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") throw HelpRequested{commandHelp(spec)};
  }
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    const bool optionWord = isOption(a, spec.syntax);
    const OptionSpec* option = optionWord ? findOption(spec, a) : nullptr;
    if (!optionWord) {
      positional_.push_back(a);
    } else if (option && option->value.empty()) {
      options_[a] = "";
    } else if (option) {
      if (i + 1 >= argc) throw InputError(command_ + "option " + a + " needs a value");
      options_[a] = argv[++i];
      if (check) check(a, options_[a]);
    } else {
      const std::string near = closestOption(spec, a);
      throw InputError(command_ + "unknown option " + a +
                       (near.empty() ? "" : " (did you mean " + near + "?)"));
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
  const double r = signedNumber(k, def);
  if (r < 0)
    throw InputError(command_ + "option " + k + " expects a non-negative number, got '" + get(k) +
                     "'");
  return r;
}

double Args::signedNumber(const std::string& k, double def) const {
  if (!has(k)) return def;
  const std::string v = get(k);
  char* end = nullptr;
  const double r = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || !std::isfinite(r))
    throw InputError(command_ + "option " + k + " expects a number, got '" + v + "'");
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

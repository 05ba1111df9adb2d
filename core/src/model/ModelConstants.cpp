#include "lobe/model/ModelConstants.h"

#include <cstdio>

namespace lobe::model {
namespace {

// 17 significant digits round-trip a double; a ".0" keeps an integer a float literal.
std::string exactLiteral(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> shaderDefines() {
  return {{"LOBE_PSI_EPSILON", exactLiteral(kPsiEpsilon)},
          {"LOBE_EXPONENT_MAX", exactLiteral(kExponentMax)},
          {"LOBE_CENTRE_NORM_MIN", exactLiteral(kCentreNormMin)}};
}

}  // namespace lobe::model

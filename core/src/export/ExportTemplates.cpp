#include "ExportTemplates.h"

#include <algorithm>

#include "lobe/util/Error.h"

namespace lobe::exports {

std::string_view templateText(std::string_view path) {
  const std::vector<TemplateFile>& files = embedded::files();
  const auto it = std::find_if(files.begin(), files.end(),
                               [&](const TemplateFile& f) { return f.path == path; });
  if (it == files.end())
    throw WorkError("export: no embedded template '" + std::string(path) + "'");
  return it->text;
}

std::string fillTemplate(std::string_view text,
                         const std::map<std::string, std::string, std::less<>>& values) {
  auto isNameChar = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  };
  std::string out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t open = text.find('@', at);
    if (open == std::string_view::npos) break;
    std::size_t close = open + 1;
    while (close < text.size() && isNameChar(text[close])) ++close;
    if (close == open + 1 || close == text.size() || text[close] != '@') {
      out.append(text, at, close - at);  // an '@' that opens no placeholder is text
      at = close;
      continue;
    }
    const std::string_view name = text.substr(open + 1, close - open - 1);
    const auto value = values.find(name);
    if (value == values.end())
      throw WorkError("export: template placeholder @" + std::string(name) + "@ has no value");
    out.append(text, at, open - at);
    out += value->second;
    at = close + 1;
    // A placeholder alone on its line takes the line end with it.
    const bool lineStart = open == 0 || text[open - 1] == '\n';
    if (lineStart && at < text.size() && text[at] == '\n') ++at;
  }
  out.append(text, at);
  return out;
}

}  // namespace lobe::exports

#pragma once
// The text templates of core/resources/export (the READMEs of an export), embedded at build time
// by cmake/EmbedExportTemplates.cmake, and the one substitution that fills them.

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace lobe::exports {

struct TemplateFile {
  std::string_view path;  // relative to core/resources/export, e.g. "README.md.in"
  std::string_view text;
};

namespace embedded {
const std::vector<TemplateFile>& files();  // generated
}

// The text of the embedded template `path`; throws WorkError when there is none.
std::string_view templateText(std::string_view path);

// `text` with every placeholder `@NAME@` (NAME of capitals, digits and '_') replaced by
// values[NAME]. A placeholder that is a whole line stands for whole lines: that line, with its
// line end, becomes the value, which is empty or ends in '\n'. Throws WorkError naming a
// placeholder that `values` lacks.
std::string fillTemplate(std::string_view text,
                         const std::map<std::string, std::string, std::less<>>& values);

}  // namespace lobe::exports

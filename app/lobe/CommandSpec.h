#pragma once
// The definitions of every `lobe` subcommand and option (docs/CLI.md). One table
// serves the parser (which words are options, and which take a value), `lobe CMD
// --help`, the "did you mean" of an unknown option, and the bash completion that
// `lobe completion bash` prints and the .deb installs.

#include <string>
#include <vector>

namespace lobe::cli {

// Which words are options; every other word is positional (a negative number, "-").
enum class OptionSyntax {
  LongOrShort,  // "--name", or "-x" with x not a digit (sample, info, slice, fit, eval)
  NotDigit,     // "-name" whose second character is not a digit (render)
  AnyDash,      // any "-name" of two or more characters (report)
};

struct OptionSpec {
  std::string name;   // "--lobes", "-o"
  std::string value;  // the value's placeholder ("J"); empty for a flag
  std::string help;   // one line, with the default in parentheses where there is one
  // Words the completion offers for the value ("cpu gl auto"); empty: a file name.
  std::string choices = {};
};

struct CommandSpec {
  std::string name;      // "fit"
  std::string synopsis;  // "INPUT -o PROJECT [options]"
  std::string summary;   // one sentence
  OptionSyntax syntax = OptionSyntax::LongOrShort;
  std::vector<OptionSpec> options;  // --help is implied
  std::string note = {};            // printed after the options
};

// Every subcommand, in the order of `lobe --help`.
const std::vector<CommandSpec>& commandSpecs();
// The subcommand called `name`; nullptr if there is none.
const CommandSpec* findCommand(const std::string& name);

// `lobe --help`: one line per subcommand.
std::string overviewHelp();
// `lobe CMD --help`: its usage, summary and every option.
std::string commandHelp(const CommandSpec& command);
// The option of `command` nearest to the unknown word `word` by edit distance, or
// "" when none is near enough to be a likely typo.
std::string closestOption(const CommandSpec& command, const std::string& word);
// A bash completion script for `lobe`, from the same table.
std::string bashCompletion();

}  // namespace lobe::cli

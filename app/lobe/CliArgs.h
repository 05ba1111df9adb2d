#pragma once
// The command-line grammar the `lobe` subcommands share (docs/CLI.md): positional
// arguments, `--flag`, `--option value` and "THETA,PHI" directions. Bad usage throws
// InputError naming the option, after the command's prefix ("render: option --view
// needs a value"; the original commands print none).

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "CommandSpec.h"
#include "lobe/btf/Sampling.h"

namespace lobe::cli {

// `lobe CMD --help` (or -h) anywhere among the arguments: the command's help, which
// run() prints to stdout with exit code 0.
struct HelpRequested {
  std::string text;
};

// Options and positional arguments of one subcommand, read once.
class Args {
 public:
  // Sees each option's value as it is read, so that a bad value is reported in
  // command-line order, before the options after it are looked at.
  using ValueCheck = std::function<void(const std::string& option, const std::string& value)>;

  // Reads argv[first, argc) by the options of `spec`: those without a value are flags,
  // the others take the next word. Every message starts with `prefix` ("render: ", or
  // "" for none); an unknown option's names the nearest valid one. Throws
  // HelpRequested for --help or -h.
  Args(int argc, char** argv, int first, const CommandSpec& spec, std::string prefix = "",
       const ValueCheck& check = {});

  bool has(const std::string& k) const { return options_.count(k) > 0; }
  std::string get(const std::string& k, const std::string& def = "") const;
  // The option's integer in lo..hi, or def when it is absent.
  long integer(const std::string& k, long def, long lo, long hi) const;
  // The option's finite non-negative number, or def when it is absent.
  double number(const std::string& k, double def) const;
  // The option's finite number of either sign, or def when it is absent.
  double signedNumber(const std::string& k, double def) const;
  const std::vector<std::string>& positional() const { return positional_; }
  // The one positional argument; `what` names it in the message ("INPUT").
  std::string onlyPositional(const char* what) const;

 private:
  std::string command_;
  std::map<std::string, std::string> options_;
  std::vector<std::string> positional_;
};

// "THETA,PHI" in degrees (theta 0..90), the value of `option`; messages start with `command`.
Direction parseDirection(const std::string& option, const std::string& value,
                         const std::string& command = "");

}  // namespace lobe::cli

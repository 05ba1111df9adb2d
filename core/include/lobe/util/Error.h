#pragma once
// Typed errors for expected failures: caught at the CLI/UI boundary
// and turned into one line that names the file and the problem.

#include <stdexcept>
#include <string>

namespace lobe {

// Bad usage or bad input: CLI exit code 2 (docs/CLI.md).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The work failed (I/O, cancelled fit): CLI exit code 1.
class WorkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lobe

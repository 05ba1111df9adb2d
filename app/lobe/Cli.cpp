#include "Cli.h"

#include <cstdio>

namespace lobe::cli {
int run(int, char**) {
  std::fprintf(stderr, "lobe: no subcommand implemented yet\n");
  return 2;
}
}  // namespace lobe::cli

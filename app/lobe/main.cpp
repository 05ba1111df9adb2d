// lobe: the command-line counterpart of Lobe Studio (docs/CLI.md).
#include "Cli.h"

int main(int argc, char** argv) {
  return lobe::cli::run(argc, argv);
}

#pragma once
namespace lobe::cli {
// Parses the command line and runs one subcommand; returns the exit code of docs/CLI.md.
int run(int argc, char** argv);
}  // namespace lobe::cli

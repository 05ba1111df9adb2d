#pragma once
// `lobe render` (docs/CLI.md): texture-space slices and scenes from a fitted project.
namespace lobe::cli {
// Returns the exit code; throws InputError (exit 2) / WorkError (exit 1) like the
// other subcommands, caught by run().
int cmdRender(int argc, char** argv);
}  // namespace lobe::cli

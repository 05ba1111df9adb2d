#pragma once
// `lobe export` (docs/CLI.md, docs/EXPORT.md): engine files from a fitted project.
namespace lobe::cli {
// Returns the exit code; throws InputError (exit 2) / WorkError (exit 1) like the
// other subcommands, caught by run().
int cmdExport(int argc, char** argv);
}  // namespace lobe::cli

#!/usr/bin/env bash
# Installs the Debian 12 packages the libFuzzer targets need (fuzz/, docs/FUZZING.md):
# clang 14 and its sanitizer and libFuzzer runtimes. The other build
# dependencies come from packaging/install-deps.sh, which does the work
# (idempotent, non-interactive, `apt-get update` only when something is missing).
set -euo pipefail
exec "$(dirname "$0")/install-deps.sh" --packages clang-14 libclang-rt-14-dev

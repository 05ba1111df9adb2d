#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/CMakeLists.txt) into BUILD_DIR and runs
# each one on a copy of its seed corpus for SECONDS seconds (default 20).
# Fails if the build fails or any target finds a crash, a sanitizer report,
# a timeout or an out-of-memory input (saved as BUILD_DIR/crash-*).
#
# Usage: fuzz/run-smoke.sh BUILD_DIR [SECONDS]
# Environment: LOBE_FUZZ_CXX (default clang++-14), LOBE_FUZZ_JOBS (default 2).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="${1:?usage: fuzz/run-smoke.sh BUILD_DIR [SECONDS]}"
seconds="${2:-20}"
cxx="${LOBE_FUZZ_CXX:-clang++-14}"

if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "run-smoke: $cxx not found (packaging/install-fuzz-deps.sh installs it)" >&2
  exit 1
fi

cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
cmake --build "$build" -j "${LOBE_FUZZ_JOBS:-2}"

run() {
  local target="$1" corpus="$2"
  # Inputs found during the run go to a scratch copy, not into the tree.
  local work="$build/corpus-$target"
  rm -rf "$work"
  mkdir -p "$work"
  cp -r "$here/corpus/$corpus/." "$work/"
  echo "run-smoke: $target for ${seconds} s"
  "$build/$target" "$work" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$build/crash-$target-"
}

run fuzz_btf btf
run fuzz_image_names names
echo "run-smoke: no crashes"

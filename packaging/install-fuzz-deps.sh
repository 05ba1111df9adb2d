#!/usr/bin/env bash
# Installs the Debian 12 packages the libFuzzer targets need (fuzz/, docs/FUZZING.md):
# clang 14 and its sanitizer and libFuzzer runtimes. The other build
# dependencies come from packaging/install-deps.sh.
# Idempotent, non-interactive, runs `apt-get update` only when something is missing.
set -euo pipefail

PACKAGES=(clang-14 libclang-rt-14-dev)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-fuzz-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install-fuzz-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null

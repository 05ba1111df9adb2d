#!/usr/bin/env bash
# Installs the test tools that Debian does not package: Khronos' glTF-Validator (npm
# package gltf-validator, pinned), which tests/io runs with node on every glTF that
# `lobe export` writes. Called by packaging/install-deps.sh; idempotent. Needs node
# and npm (Debian's nodejs and npm packages where neither is installed) and npm's
# registry. The prefix is what CMake's LOBE_GLTF_VALIDATOR_DIR expects by default.
set -euo pipefail

PREFIX="${LOBE_TEST_DEPS_PREFIX:-/usr/local/lib/lobe-test-deps}"
VALIDATOR="gltf-validator@2.0.0-dev.3.10"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  "$(dirname "$0")/install-deps.sh" --packages nodejs npm
fi

installed="$(node -e "try{console.log(require('$PREFIX/node_modules/gltf-validator/package.json').version)}catch(e){}")"
if [ "gltf-validator@$installed" = "$VALIDATOR" ]; then
  echo "install-test-deps: $VALIDATOR already installed in $PREFIX"
  exit 0
fi
echo "install-test-deps: installing $VALIDATOR into $PREFIX"
$SUDO mkdir -p "$PREFIX"
$SUDO npm install --prefix "$PREFIX" --no-audit --no-fund --no-save "$VALIDATOR"

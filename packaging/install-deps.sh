#!/usr/bin/env bash
# Installs every Debian 12 package that Lobe Studio's build and tests need.
# Idempotent, non-interactive, runs `apt-get update` once. Run as root (or via sudo).
set -euo pipefail

# OpenImageIO's CMake config references /usr/bin/iconvert and the OpenCV headers,
# so openimageio-tools and libopencv-core-dev are needed for find_package(OpenImageIO).
PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev libtbb-dev liblbfgsb-dev
  libopenimageio-dev libopenexr-dev libimath-dev
  nlohmann-json3-dev
  openimageio-tools libopencv-core-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format
  libepoxy-dev libegl-dev libgl-dev libegl1 libegl-mesa0 libgl1-mesa-dri
  libcairo2-dev fonts-dejavu-core
  qt6-base-dev qt6-base-dev-tools qt6-charts-dev qt6-svg-dev libqt6opengl6-dev
  libvulkan-dev qt6-qpa-plugins xvfb xauth
  dpkg-dev desktop-file-utils appstream
  glslang-tools spirv-tools mono-mcs python3
)
# lobe-studio: Qt 6.4 Widgets, OpenGLWidgets, Charts, Svg and Test (Qt6Gui's CMake
# package looks for the Vulkan headers); its Qt Test tests that need GL run under
# Xvfb (xvfb-run needs xauth). Packaging: dpkg-shlibdeps (dpkg-dev) for
# `cpack -G DEB`, and the validators of the .desktop and AppStream files.
# Cairo (libcairo2-dev) draws `lobe report`'s SVG and PNG plots; fonts-dejavu-core is
# their font.
# OpenGL 4.3 through libepoxy and EGL: Mesa's llvmpipe (libgl1-mesa-dri) gives a
# headless GL 4.5 core context on machines without a GPU, so the GPU tests run in CI.
# The export tests (tests/io/ExportCompileTest.cpp) compile every generated shader:
# glslang-tools (glslangValidator: GLSL 4.30, GLSL ES 3.00, Vulkan GLSL and, through
# its HLSL front end, the HLSL, Unity and Unreal products), spirv-tools (spirv-val on
# the SPIR-V it writes) and mono-mcs (the Unity import script, C#, against a stub of
# the Unity API), python3 (py_compile of the Unreal import script).
# packaging/install-test-deps.sh then adds Khronos' glTF-Validator
# (npm) for the glTF test.
# `install-deps.sh --packages P...` installs just those, the same way
# (packaging/install-fuzz-deps.sh and install-test-deps.sh use it).
TEST_DEPS=1
if [ "${1:-}" = "--packages" ]; then
  shift
  PACKAGES=("$@")
  TEST_DEPS=0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null
fi

if [ "$TEST_DEPS" = 1 ]; then "$(dirname "$0")/install-test-deps.sh"; fi

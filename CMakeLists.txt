cmake_minimum_required(VERSION 3.25)
project(LobeStudio VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(LOBE_NATIVE "Tune for the build machine's CPU (-march=native)" ON)
option(LOBE_BUILD_TESTS "Build the test suite" ON)
option(LOBE_BUILD_BENCH "Build the benchmarks" ON)
option(LOBE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(Imath REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(LBFGSB REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# Compiler warnings for every project target (STYLE.md: -Wall -Wextra clean).
add_library(lobe_warnings INTERFACE)
add_library(lobe::warnings ALIAS lobe_warnings)
target_compile_options(lobe_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local)
# GCC 12 with -march=native on AVX-512 machines reports false -Wmaybe-uninitialized
# inside Eigen's vectorised double kernels (avx512fintrin.h); GCC 13 no longer does.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(lobe_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

# Optimisation flags shared by every target that runs numerical kernels.
add_library(lobe_arch INTERFACE)
add_library(lobe::arch ALIAS lobe_arch)
if(LOBE_NATIVE)
  target_compile_options(lobe_arch INTERFACE -march=native)
endif()
if(LOBE_SANITIZE)
  target_compile_options(lobe_arch INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(lobe_arch INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(gpu)
add_subdirectory(app)

if(LOBE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LOBE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# libFuzzer targets for the input parsers (docs/FUZZING.md). A standalone
# project, so that only the parsers are built with the fuzzer's
# instrumentation; it compiles the core sources it needs directly:
#
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14
#   cmake --build build-fuzz -j2
#   build-fuzz/fuzz_btf fuzz/corpus/btf -runs=1000000
#
# fuzz/run-smoke.sh does all of this for a bounded time per target.
cmake_minimum_required(VERSION 3.25)
project(LobeFuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  # Optimised enough to run fast, with Eigen's and the standard library's
  # assertions kept (no NDEBUG): an out-of-range index aborts, and so counts.
  set(CMAKE_BUILD_TYPE FuzzDebug CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_FUZZDEBUG "-O1 -g")

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++-14 "
                      "(packaging/install-fuzz-deps.sh installs it)")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Imath REQUIRED)

set(LOBE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(LOBE_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)

# The parsers under test, instrumented for coverage but without libFuzzer's main.
add_library(lobe_fuzz_parsers STATIC
  ${LOBE_ROOT}/core/src/io/Ubo2014Reader.cpp
  ${LOBE_ROOT}/core/src/io/Ubo2014Format.cpp
  ${LOBE_ROOT}/core/src/io/ImageName.cpp
  ${LOBE_ROOT}/core/src/util/MappedFile.cpp
  ${LOBE_ROOT}/core/src/btf/Sampling.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/BtfSourceDefault.cpp)
target_include_directories(lobe_fuzz_parsers PUBLIC ${LOBE_ROOT}/core/include)
target_link_libraries(lobe_fuzz_parsers PUBLIC Eigen3::Eigen Imath::Imath)
target_compile_options(lobe_fuzz_parsers PUBLIC -fsanitize=fuzzer-no-link ${LOBE_SANITIZERS}
                                                -Wall -Wextra)
target_link_options(lobe_fuzz_parsers PUBLIC ${LOBE_SANITIZERS})

foreach(target fuzz_btf fuzz_image_names)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE lobe_fuzz_parsers)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpus (fuzz/corpus/btf): small files of each signature.
add_executable(make_btf_corpus make_btf_corpus.cpp ${LOBE_ROOT}/core/src/io/Ubo2014Writer.cpp
                               ${LOBE_ROOT}/core/src/btf/Btf.cpp)
target_link_libraries(make_btf_corpus PRIVATE lobe_fuzz_parsers)

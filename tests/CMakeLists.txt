find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test folder; the folder name is the CTest label
# (`ctest -L core`, `ctest -L io`, `ctest -L numerics`).
function(lobe_add_test_folder folder)
  set(extra_libs ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target lobe_tests_${folder})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE lobe::core lobe::warnings GTest::gtest_main OpenImageIO::OpenImageIO ${extra_libs})
  target_compile_definitions(${target} PRIVATE LOBE_CLI_PATH="$<TARGET_FILE:lobe>"
                                                LOBE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  add_dependencies(${target} lobe)
  gtest_discover_tests(${target} PROPERTIES LABELS ${folder} DISCOVERY_TIMEOUT 60)
endfunction()

lobe_add_test_folder(core)
lobe_add_test_folder(io)
# The export tests check their products with real tools (docs/EXPORT.md, "Compiled
# here"): packaging/install-deps.sh installs them. A tool not found here makes those
# tests fail with its name, never skip.
find_program(LOBE_GLSLANG_VALIDATOR glslangValidator)
find_program(LOBE_SPIRV_VAL spirv-val)
find_program(LOBE_MCS mcs)
find_program(LOBE_NODE node)
find_program(LOBE_PYTHON3 python3)
set(LOBE_GLTF_VALIDATOR_DIR /usr/local/lib/lobe-test-deps/node_modules/gltf-validator
    CACHE PATH "Khronos' glTF-Validator (npm gltf-validator), packaging/install-test-deps.sh")
target_compile_definitions(lobe_tests_io PRIVATE
  LOBE_GLSLANG_VALIDATOR="${LOBE_GLSLANG_VALIDATOR}" LOBE_SPIRV_VAL="${LOBE_SPIRV_VAL}"
  LOBE_MCS="${LOBE_MCS}" LOBE_NODE="${LOBE_NODE}" LOBE_PYTHON3="${LOBE_PYTHON3}"
  LOBE_GLTF_VALIDATOR_DIR="${LOBE_GLTF_VALIDATOR_DIR}")
lobe_add_test_folder(numerics lobe::gpu_internals)
# GPU tests run on llvmpipe in CI and never skip: no GL 4.3 context is a failure.
lobe_add_test_folder(gpu lobe::gpu_internals)
# Qt Test tests of lobe-studio's widgets (label ui), see tests/ui/CMakeLists.txt.
if(LOBE_BUILD_GUI)
  add_subdirectory(ui)
endif()

# The desktop entry and the AppStream metadata that the .deb installs (label packaging).
if(LOBE_BUILD_GUI)
  find_program(LOBE_DESKTOP_FILE_VALIDATE desktop-file-validate REQUIRED)
  find_program(LOBE_APPSTREAMCLI appstreamcli REQUIRED)
  add_test(NAME packaging.desktop_entry
           COMMAND ${LOBE_DESKTOP_FILE_VALIDATE}
                   ${CMAKE_SOURCE_DIR}/packaging/org.lobestudio.LobeStudio.desktop)
  add_test(NAME packaging.appstream_metainfo
           COMMAND ${LOBE_APPSTREAMCLI} validate --no-net --explain
                   ${CMAKE_SOURCE_DIR}/packaging/org.lobestudio.LobeStudio.metainfo.xml)
  set_tests_properties(packaging.desktop_entry packaging.appstream_metainfo
                       PROPERTIES LABELS packaging)
endif()

# libFuzzer smoke run (docs/FUZZING.md), only where clang++-14 is installed:
# builds fuzz/ into the build tree and runs each target for 15 s.
find_program(LOBE_CLANGXX_14 clang++-14)
if(LOBE_CLANGXX_14)
  add_test(NAME fuzz_smoke COMMAND ${CMAKE_SOURCE_DIR}/fuzz/run-smoke.sh ${CMAKE_BINARY_DIR}/fuzz 15)
  set_tests_properties(fuzz_smoke PROPERTIES LABELS fuzz TIMEOUT 600
                                             ENVIRONMENT LOBE_FUZZ_CXX=${LOBE_CLANGXX_14})
endif()

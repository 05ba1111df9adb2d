find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test folder; the folder name is the CTest label
# (`ctest -L core`, `ctest -L io`, `ctest -L numerics`).
function(lobe_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target lobe_tests_${folder})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE lobe::core lobe::warnings GTest::gtest_main OpenImageIO::OpenImageIO)
  target_compile_definitions(${target} PRIVATE LOBE_CLI_PATH="$<TARGET_FILE:lobe>")
  add_dependencies(${target} lobe)
  gtest_discover_tests(${target} PROPERTIES LABELS ${folder} DISCOVERY_TIMEOUT 60)
endfunction()

lobe_add_test_folder(core)
lobe_add_test_folder(io)
lobe_add_test_folder(numerics)

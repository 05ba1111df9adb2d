# Qt Test tests that drive lobe-studio's real widgets (label ui). One executable
# per *Test.cpp (each ends with QTEST_MAIN and includes its .moc). Files named
# *GlTest.cpp need an OpenGL context and run under Xvfb, started by the test
# command itself (xvfb-run); the others run on the offscreen platform.
set(CMAKE_AUTOMOC ON)
find_program(LOBE_XVFB_RUN xvfb-run REQUIRED)
file(GLOB LOBE_UI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*Test.cpp)
file(GLOB LOBE_UI_TEST_HELPERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
# A per-test TIMEOUT wins over ctest --timeout, so the sanitizer build (where the
# real CLI fits inside these tests run tens of times slower) sets its own.
# The longest event-loop stall the fit tests allow (test::kStallBoundMs). Under the
# sanitizers, on a loaded machine, the GUI thread was seen blocked (neither running
# nor waiting for a CPU) for 107 ms, and busy for 101 ms, with its own code slowed
# by the instrumentation (docs/TESTING.md).
if(LOBE_SANITIZE)
  set(LOBE_UI_TEST_TIMEOUT 3600)
  set(LOBE_UI_STALL_BOUND_MS 500)
else()
  set(LOBE_UI_TEST_TIMEOUT 900)
  set(LOBE_UI_STALL_BOUND_MS 100)
endif()
foreach(source ${LOBE_UI_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  set(target lobe_ui_${name})
  add_executable(${target} ${source} ${LOBE_UI_TEST_HELPERS})
  target_link_libraries(${target} PRIVATE lobe::ui lobe::warnings Qt6::Test)
  # ui/src too: the tests look at private widgets (the fit chart).
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                               ${CMAKE_SOURCE_DIR}/tests/common
                                               ${CMAKE_SOURCE_DIR}/ui/src)
  target_compile_definitions(${target} PRIVATE LOBE_CLI_PATH="$<TARGET_FILE:lobe>"
                                               LOBE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               LOBE_UI_STALL_BOUND_MS=${LOBE_UI_STALL_BOUND_MS})
  add_dependencies(${target} lobe)
  # MainWindowTest runs the lobe-studio binary (next to lobe) by its command line.
  if(TARGET lobe-studio)
    add_dependencies(${target} lobe-studio)
  endif()
  set(labels ui)
  if(name STREQUAL "LayoutGlTest")
    # One Xvfb screen per case: 1366x768, 1920x1080, and 1920x1080 at twice the
    # scale (a 960x540 logical screen), each with the default layout it should get.
    foreach(case "1366x768|1366x768|medium|1" "1920x1080|1920x1080|wide|1"
                 "1920x1080.scale2|1920x1080|narrow|2")
      string(REPLACE "|" ";" fields "${case}")
      list(GET fields 0 label)
      list(GET fields 1 screen)
      list(GET fields 2 layout)
      list(GET fields 3 scale)
      add_test(NAME ui.${name}.${label}
               COMMAND ${LOBE_XVFB_RUN} -a -s "-screen 0 ${screen}x24" $<TARGET_FILE:${target}>)
      set_tests_properties(ui.${name}.${label} PROPERTIES
        RESOURCE_LOCK xvfb LABELS "ui;gl" TIMEOUT ${LOBE_UI_TEST_TIMEOUT}
        ENVIRONMENT "LOBE_LAYOUT_NAME=${label};LOBE_EXPECT_SCREEN=${screen};LOBE_EXPECT_LAYOUT=${layout};QT_SCALE_FACTOR=${scale}")
    endforeach()
    continue()
  endif()
  if(name MATCHES "GlTest$")
    # Label gl as well: these draw through Mesa, which .ci/sanitize runs without
    # leak detection (llvmpipe's own leaks; see there).
    list(APPEND labels gl)
    add_test(NAME ui.${name}
             COMMAND ${LOBE_XVFB_RUN} -a -s "-screen 0 1920x1200x24" $<TARGET_FILE:${target}>)
    # xvfb-run -a picks a free display number racily: one Xvfb test at a time.
    set_tests_properties(ui.${name} PROPERTIES RESOURCE_LOCK xvfb)
  else()
    add_test(NAME ui.${name} COMMAND ${target})
    set_tests_properties(ui.${name} PROPERTIES ENVIRONMENT QT_QPA_PLATFORM=offscreen)
  endif()
  set_tests_properties(ui.${name} PROPERTIES LABELS "${labels}" TIMEOUT ${LOBE_UI_TEST_TIMEOUT})
endforeach()

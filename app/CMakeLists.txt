file(GLOB LOBE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lobe/*.cpp)
add_executable(lobe ${LOBE_CLI_SOURCES})
target_link_libraries(lobe PRIVATE lobe::core lobe::gpu lobe::warnings)
install(TARGETS lobe RUNTIME DESTINATION bin)

if(LOBE_BUILD_GUI)
  file(GLOB LOBE_STUDIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lobe-studio/*.cpp)
  add_executable(lobe-studio ${LOBE_STUDIO_SOURCES})
  target_link_libraries(lobe-studio PRIVATE lobe::ui lobe::warnings)
  install(TARGETS lobe-studio RUNTIME DESTINATION bin)
endif()

# Bash completion from the same option table as the parser (`lobe completion bash`),
# installed where bash-completion looks for it.
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/lobe.bash-completion
                   COMMAND lobe completion bash > ${CMAKE_CURRENT_BINARY_DIR}/lobe.bash-completion
                   DEPENDS lobe
                   COMMENT "Generating the bash completion of lobe")
add_custom_target(lobe_bash_completion ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/lobe.bash-completion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lobe.bash-completion
        DESTINATION share/bash-completion/completions RENAME lobe)

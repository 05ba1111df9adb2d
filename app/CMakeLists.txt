file(GLOB LOBE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lobe/*.cpp)
add_executable(lobe ${LOBE_CLI_SOURCES})
target_link_libraries(lobe PRIVATE lobe::core lobe::gpu lobe::warnings)
install(TARGETS lobe RUNTIME DESTINATION bin)

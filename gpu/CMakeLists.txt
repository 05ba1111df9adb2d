# lobe::gpu: the OpenGL 4.3 core context (headless EGL or the GUI's), the shader
# library, the compute gradient backend and the renderer (README.md, "Layout"). GL entry
# points come through libepoxy.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)

set(LOBE_SHADER_DIR ${CMAKE_SOURCE_DIR}/shaders)
file(GLOB_RECURSE LOBE_SHADER_FILES CONFIGURE_DEPENDS
     ${LOBE_SHADER_DIR}/*.glsl ${LOBE_SHADER_DIR}/*.comp ${LOBE_SHADER_DIR}/*.vert
     ${LOBE_SHADER_DIR}/*.frag ${LOBE_SHADER_DIR}/*.hlsl ${LOBE_SHADER_DIR}/*.gdshader)
set(LOBE_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedShaders.cpp)
add_custom_command(
  OUTPUT ${LOBE_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${LOBE_SHADER_DIR} -DOUTPUT=${LOBE_EMBEDDED_SHADERS}
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${LOBE_SHADER_FILES} ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
          ${CMAKE_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding shaders/")

file(GLOB_RECURSE LOBE_GPU_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lobe_gpu STATIC ${LOBE_GPU_SOURCES} ${LOBE_EMBEDDED_SHADERS})
add_library(lobe::gpu ALIAS lobe_gpu)
target_include_directories(lobe_gpu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lobe_gpu PUBLIC lobe::core PkgConfig::EPOXY PRIVATE lobe::warnings)

# The GL implementation headers of gpu/src, for white-box tests and benchmarks
# only: the public headers (include/) carry no GL type.
add_library(lobe_gpu_internals INTERFACE)
add_library(lobe::gpu_internals ALIAS lobe_gpu_internals)
target_include_directories(lobe_gpu_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lobe_gpu_internals INTERFACE lobe::gpu)

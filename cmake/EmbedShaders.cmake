# Writes OUTPUT: a C++ source that holds every shader file under SHADER_DIR as
# bytes, keyed by its path relative to SHADER_DIR (gpu/ShaderLibrary resolves
# #include against these at load time). Run at build time by gpu/CMakeLists.txt,
# so the GLSL stays in .glsl files and never in C++ string literals.
set(EMBED_DIR ${SHADER_DIR})
set(EMBED_PATTERNS *.glsl *.comp *.vert *.frag *.hlsl *.gdshader)
set(EMBED_OUTPUT ${OUTPUT})
set(EMBED_SOURCE_NAME "shaders/")
set(EMBED_HEADER "lobe/gpu/ShaderLibrary.h")
set(EMBED_NAMESPACE "lobe::gpu::embedded")
set(EMBED_TYPE "ShaderFile")
include(${CMAKE_CURRENT_LIST_DIR}/EmbedFiles.cmake)

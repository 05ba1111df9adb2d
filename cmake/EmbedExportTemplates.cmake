# Writes OUTPUT: a C++ source that holds every template under TEMPLATE_DIR
# (core/resources/export) as bytes, keyed by its path relative to TEMPLATE_DIR
# (core/src/export/ExportTemplates.h). Run at build time by core/CMakeLists.txt,
# so the READMEs' prose stays in .md.in files and never in C++ string literals.
set(EMBED_DIR ${TEMPLATE_DIR})
set(EMBED_PATTERNS *.md.in)
set(EMBED_OUTPUT ${OUTPUT})
set(EMBED_SOURCE_NAME "core/resources/export/")
set(EMBED_HEADER ${HEADER})
set(EMBED_NAMESPACE "lobe::exports::embedded")
set(EMBED_TYPE "TemplateFile")
include(${CMAKE_CURRENT_LIST_DIR}/EmbedFiles.cmake)

# Writes OUTPUT: a C++ source that holds every template under TEMPLATE_DIR
# (core/resources/export) as bytes, keyed by its path relative to TEMPLATE_DIR
# (core/src/export/ExportTemplates.h), with the engine import scripts (engines/). Run
# at build time by core/CMakeLists.txt, so the READMEs' prose and the scripts stay in
# their own files and never in C++ string literals.
set(EMBED_DIR ${TEMPLATE_DIR})
set(EMBED_PATTERNS *.md.in *.cs *.py *.gd)
set(EMBED_OUTPUT ${OUTPUT})
set(EMBED_SOURCE_NAME "core/resources/export/")
set(EMBED_HEADER ${HEADER})
set(EMBED_NAMESPACE "lobe::exports::embedded")
set(EMBED_TYPE "TemplateFile")
include(${CMAKE_CURRENT_LIST_DIR}/EmbedFiles.cmake)
